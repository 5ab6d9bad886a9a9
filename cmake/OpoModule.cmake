# opo_add_module(NAME SOURCES ... PUBLIC_DEPS ... PRIVATE_DEPS ...)
# One library per module (static; shared with -DBUILD_SHARED_LIBS=ON), public headers under
# <module>/include/opo/<module>/. Installed and exported as opo::<module> (cmake/opoConfig.cmake.in).
function(opo_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(opo_${name} ${ARG_SOURCES})  # static, or shared with BUILD_SHARED_LIBS
  add_library(opo::${name} ALIAS opo_${name})
  set_target_properties(opo_${name} PROPERTIES EXPORT_NAME ${name})  # opo::<name> when installed
  target_include_directories(opo_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(opo_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_options(opo_${name} PRIVATE ${OPO_WARNING_FLAGS})
  # Components (the .deb packages, CMakeLists.txt): a shared library runs the opo binary (runtime);
  # headers, static libraries and the .so link are for building on opo (dev).
  install(TARGETS opo_${name} EXPORT opoTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT dev)
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
endfunction()
