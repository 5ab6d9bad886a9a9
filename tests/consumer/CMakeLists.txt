# A package built on an installed opo (tests/consumer/consumer_check.sh builds it): it finds opo
# with find_package and plans the bundled bed with the installed robot.
cmake_minimum_required(VERSION 3.20)
project(opo_consumer LANGUAGES C CXX)  # C: VTK's MPI target, found through PCL, needs it
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(opo 0.1 REQUIRED)
add_executable(plan_bed plan_bed.cpp)
target_link_libraries(plan_bed PRIVATE opo::planning)
target_compile_definitions(plan_bed PRIVATE OPO_DATA_DIR="${opo_DATA_DIR}")
