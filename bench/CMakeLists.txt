# Google Benchmark programs. Run: build/bin/bench_<name> (see README "Performance").
function(opo_add_bench name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark)
  target_compile_options(${name} PRIVATE ${OPO_WARNING_FLAGS})
  target_compile_definitions(${name} PRIVATE OPO_ROBOT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/robot/config")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endfunction()

# main() with opo's process allocator (bench_main.cpp), for the benchmarks that allocate frames.
add_library(opo_bench_main STATIC bench_main.cpp)
target_link_libraries(opo_bench_main PRIVATE opo::core benchmark::benchmark)
target_compile_options(opo_bench_main PRIVATE ${OPO_WARNING_FLAGS})

opo_add_bench(bench_kinematics kinematics_bench.cpp opo::robot)
opo_add_bench(bench_planner planner_bench.cpp opo::planning opo_bench_main)
opo_add_bench(bench_mapping mapping_bench.cpp opo::mapping opo::datasets octomap opo_bench_main)
target_compile_definitions(bench_mapping PRIVATE OPO_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")
opo_add_bench(bench_renderer renderer_bench.cpp opo::sim)
target_compile_definitions(bench_renderer PRIVATE OPO_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")
opo_add_bench(bench_tracking tracking_bench.cpp opo::sim opo_bench_main)
target_compile_definitions(bench_tracking PRIVATE OPO_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets"
  OPO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# opo's own algorithms against PCL's, dynamicEDT3D's and OpenCV's (docs/dependencies.md). The two
# references opo does not otherwise need are measured when installed (libdynamicedt3d-dev,
# libopencv-contrib-dev).
find_package(PCL 1.10 REQUIRED COMPONENTS common io features filters sample_consensus search kdtree segmentation)
opo_add_bench(bench_dependencies dependencies_bench.cpp opo::perception opo::datasets opo::planning octomap
  pcl_common pcl_features pcl_filters pcl_sample_consensus pcl_search pcl_kdtree pcl_segmentation)
target_include_directories(bench_dependencies SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(bench_dependencies PRIVATE OPO_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")
find_package(dynamicEDT3D QUIET)
if(dynamicEDT3D_FOUND)
  target_compile_definitions(bench_dependencies PRIVATE OPO_BENCH_DYNAMICEDT3D)
  target_include_directories(bench_dependencies SYSTEM PRIVATE ${DYNAMICEDT3D_INCLUDE_DIRS})
  target_link_libraries(bench_dependencies PRIVATE ${DYNAMICEDT3D_LIBRARIES})
endif()
find_package(OpenCV QUIET COMPONENTS core rgbd)
if(OpenCV_FOUND AND TARGET opencv_rgbd)
  target_compile_definitions(bench_dependencies PRIVATE OPO_BENCH_OPENCV_RGBD)
  target_include_directories(bench_dependencies SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(bench_dependencies PRIVATE opencv_core opencv_rgbd)
endif()
