#!/usr/bin/env bash
# ASan + UBSan build of the unit and integration tests, and their run.
#   scripts/sanitize.sh                  every test of the unit and integration labels
#   scripts/sanitize.sh TARGET...        only these test executables (e.g. test_core_yaml)
# BUILD_DIR (default build-sanitize) and JOBS (default 2) from the environment.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build-sanitize}
JOBS=${JOBS:-2}
LABELS="unit|integration"
bash scripts/install_deps.sh
# -O1 keeps the sanitized tests quick enough; -g1 gives the reports' stack traces file:line at a
# fraction of -g's compile time.
test -f "$BUILD_DIR/CMakeCache.txt" ||
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DOPO_SANITIZE=ON -DOPO_BUILD_BENCH=OFF
if [ $# -gt 0 ]; then
  targets=("$@")
else
  # The test executables of those labels (tests/CMakeLists.txt sets OPO_TEST_LABEL before them).
  mapfile -t targets < <(awk '/set\(OPO_TEST_LABEL/ {label=$2} /^opo_add_test\(/ {sub(/opo_add_test\(/, ""); print label, $1}' \
    tests/CMakeLists.txt | tr -d ')' | awk -v re="^(${LABELS})$" '$1 ~ re {print $2}')
fi
cmake --build "$BUILD_DIR" -j"$JOBS" --target "${targets[@]}"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
if [ $# -gt 0 ]; then
  for t in "${targets[@]}"; do "$BUILD_DIR/tests/$t"; done
else
  cd "$BUILD_DIR" && ctest --output-on-failure -j"$JOBS" -L "$LABELS" --timeout 1800
fi
