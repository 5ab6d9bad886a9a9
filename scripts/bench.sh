#!/usr/bin/env bash
# Runs every benchmark program once, pinned to one core when taskset is available.
set -euo pipefail
BUILD_DIR=${1:-build}
PIN=""
command -v taskset >/dev/null && PIN="taskset -c 0"
for b in "$BUILD_DIR"/bin/bench_*; do
  echo "== $(basename "$b")"
  $PIN "$b" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
done
