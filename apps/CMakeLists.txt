add_library(opo_cli src/cli.cpp src/commands.cpp src/cmd_fk.cpp src/cmd_project.cpp
  src/cmd_plan.cpp src/cmd_run.cpp src/plan_figure.cpp src/cmd_segment.cpp src/cmd_map.cpp src/map_outputs.cpp src/cmd_sim.cpp src/sim_report.cpp
  src/cmd_scene.cpp src/cmd_eval.cpp src/eval_figure.cpp src/sim_job.cpp)
add_library(opo::cli ALIAS opo_cli)
set_target_properties(opo_cli PROPERTIES EXPORT_NAME cli)
target_include_directories(opo_cli PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                   PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(opo_cli PUBLIC opo::eval PRIVATE CLI11::CLI11 opencv_core opencv_imgproc opencv_imgcodecs)
# The source tree: the last place data_dirs() looks, after --data-dir, OPO_DATA_DIR and the install.
target_compile_definitions(opo_cli PRIVATE OPO_DEFAULT_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets"
  OPO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config" OPO_ROBOT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/robot/config"
  OPO_VERSION="${PROJECT_VERSION}")
target_compile_options(opo_cli PRIVATE ${OPO_WARNING_FLAGS})

add_executable(opo src/main.cpp)
target_link_libraries(opo PRIVATE opo_cli)
target_compile_options(opo PRIVATE ${OPO_WARNING_FLAGS})
install(TARGETS opo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(TARGETS opo_cli EXPORT opoTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT dev)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
set_target_properties(opo PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
