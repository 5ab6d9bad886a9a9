# Every third-party dependency is a Debian 12 package (scripts/install_deps.sh installs them).
# Imported targets are linked so their headers arrive as -isystem.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)          # target: yaml-cpp (no namespace in 0.7)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)      # header-only: Boost.Math (Student-t quantiles)
find_package(Ceres REQUIRED)
find_package(fcl REQUIRED)
find_package(octomap REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PCL 1.10 REQUIRED COMPONENTS common io)  # bench/ finds the algorithm components it compares
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
if(OPO_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(OPO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
# ROS 1 bags (librosbag-dev, libsensor-msgs-dev): the imported target opo_rosbag. The same file
# defines it for packages built on an installed opo (opoConfig.cmake).
include(${CMAKE_CURRENT_LIST_DIR}/opoFindRosbag.cmake)
