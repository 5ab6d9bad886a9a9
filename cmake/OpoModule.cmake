# opo_add_module(NAME SOURCES ... PUBLIC_DEPS ... PRIVATE_DEPS ...)
# One library per module (static; shared with -DBUILD_SHARED_LIBS=ON), public headers under
# <module>/include/opo/<module>/.
function(opo_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(opo_${name} ${ARG_SOURCES})  # static, or shared with BUILD_SHARED_LIBS
  add_library(opo::${name} ALIAS opo_${name})
  target_include_directories(opo_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(opo_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_options(opo_${name} PRIVATE ${OPO_WARNING_FLAGS})
  install(TARGETS opo_${name} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
