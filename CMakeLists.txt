cmake_minimum_required(VERSION 3.20)
# C is needed: VTK's MPI target (pulled in by PCL) fails to generate without it.
project(opo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OPO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(OPO_BUILD_BENCH "Build the Google Benchmark programs" ON)
# AddressSanitizer + UndefinedBehaviorSanitizer on everything opo compiles (scripts/sanitize.sh);
# any finding aborts the test that hit it.
option(OPO_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(OPO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for everything opo compiles (libraries, the CLI, tests, benchmarks); OPO_WERROR makes
# them errors (CI turns it on).
option(OPO_WERROR "Treat compiler warnings as errors" OFF)
set(OPO_WARNING_FLAGS -Wall -Wextra -Wpedantic -Wshadow)
if(OPO_WERROR)
  list(APPEND OPO_WARNING_FLAGS -Werror)
endif()

include(GNUInstallDirs)
option(BUILD_SHARED_LIBS "Build the module libraries as shared libraries" OFF)
if(BUILD_SHARED_LIBS)
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")  # an installed opo finds its libraries
endif()
include(cmake/Dependencies.cmake)
include(cmake/OpoModule.cmake)

# Module order (README "Architecture"): each module includes only modules listed before it.
foreach(module core robot perception datasets tracking mapping slam planning active sim eval apps)
  add_subdirectory(${module})
endforeach()

# `cmake --install`: the opo binary, the libraries and their headers (per module), and the data
# the binary finds at run time in <prefix>/share/opo, laid out as in the source tree
# (apps/src/commands.h, data_dirs()).
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/opo/config COMPONENT runtime)
install(DIRECTORY robot/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/opo/robot/config COMPONENT runtime)
install(FILES LICENSE NOTICE README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
install(DIRECTORY datasets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/opo/datasets COMPONENT runtime
        PATTERN include EXCLUDE PATTERN src EXCLUDE PATTERN CMakeLists.txt EXCLUDE)  # the module's code

# find_package(opo): the exported targets (opo::<module>) and cmake/opoConfig.cmake.in.
include(CMakePackageConfigHelpers)
set(OPO_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/opo)
set(OPO_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/opo)
install(EXPORT opoTargets NAMESPACE opo:: DESTINATION ${OPO_INSTALL_CMAKEDIR} COMPONENT dev)
configure_package_config_file(cmake/opoConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/opoConfig.cmake
                              INSTALL_DESTINATION ${OPO_INSTALL_CMAKEDIR} PATH_VARS OPO_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/opoConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/opoConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/opoConfigVersion.cmake
              cmake/opoFindRosbag.cmake
        DESTINATION ${OPO_INSTALL_CMAKEDIR} COMPONENT dev)
include(cmake/Packaging.cmake)  # cpack -G DEB

if(OPO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OPO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
