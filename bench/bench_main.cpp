// main() of the benchmarks that run with the process allocator opo's programs use (large
// per-frame buffers; see core/io.h configure_process_allocator).
#include <benchmark/benchmark.h>

#include "opo/core/io.h"

int main(int argc, char** argv) {
  opo::configure_process_allocator();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
