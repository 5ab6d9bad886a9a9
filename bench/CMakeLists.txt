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

