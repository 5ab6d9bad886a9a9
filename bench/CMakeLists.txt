# Google Benchmark programs. Run: build/bin/bench_<name> (see README "Performance").
function(opo_add_bench name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endfunction()

opo_add_bench(bench_kinematics kinematics_bench.cpp opo::robot)
opo_add_bench(bench_planner planner_bench.cpp opo::planning)
opo_add_bench(bench_mapping mapping_bench.cpp opo::mapping opo::datasets octomap)
target_compile_definitions(bench_mapping PRIVATE OPO_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")
opo_add_bench(bench_renderer renderer_bench.cpp opo::sim)
target_compile_definitions(bench_renderer PRIVATE OPO_DATASETS_DIR="${PROJECT_SOURCE_DIR}/datasets")
