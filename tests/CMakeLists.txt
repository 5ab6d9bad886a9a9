include(GoogleTest)
# opo_add_test(NAME SOURCE LIBS...): one test executable per source file.
function(opo_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    OPO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    OPO_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

opo_add_test(test_core_geometry core/test_geometry.cpp opo::core)
opo_add_test(test_core_camera core/test_camera.cpp opo::core)
opo_add_test(test_core_plane core/test_plane.cpp opo::core)
opo_add_test(test_core_ellipsoid core/test_ellipsoid.cpp opo::core)
opo_add_test(test_core_io core/test_io.cpp opo::core)
opo_add_test(test_core_yaml core/test_yaml.cpp opo::core)
opo_add_test(test_robot_kinematics robot/test_kinematics.cpp opo::robot)
opo_add_test(test_robot_model robot/test_robot_model.cpp opo::robot)
opo_add_test(test_apps_cli apps/test_cli.cpp opo_cli)
opo_add_test(test_core_box core/test_box.cpp opo::core)
opo_add_test(test_planning_factors planning/test_factors.cpp opo::planning)
opo_add_test(test_planning_planner planning/test_planner.cpp opo::planning)
