#!/usr/bin/env bash
# The consumer test (issue: packaging): cmake --install into a temporary prefix, then a separate
# CMake project (this folder) finds the package with find_package(opo), links opo::planning,
# and plans the bed with the installed robot model.
# Usage: consumer_check.sh BUILD_DIR
set -euo pipefail
build=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d /tmp/opo_consumer_XXXXXX)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
for f in opoConfig.cmake opoConfigVersion.cmake opoTargets.cmake opoFindRosbag.cmake; do
  compgen -G "$work/prefix/lib*/cmake/opo/$f" > /dev/null || { echo "consumer_check: lib/cmake/opo/$f not installed" >&2; exit 1; }
done
if ! cmake -S "$here" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log" 2>&1; then
  echo "consumer_check: find_package(opo) failed" >&2; cat "$work/configure.log" >&2; exit 1
fi
if ! cmake --build "$work/build" > "$work/build.log" 2>&1; then
  echo "consumer_check: the consumer did not build against the installed opo" >&2; cat "$work/build.log" >&2; exit 1
fi
# The consumer's include path is the install's, not the source tree's.
if grep -rq -- "-I$(cd "$here/../.." && pwd)" "$work/build/CMakeFiles/plan_bed.dir/flags.make"; then
  echo "consumer_check: the consumer was compiled against opo's source tree" >&2; exit 1
fi
"$work/build/plan_bed"
echo "consumer_check: find_package(opo) found the installed package and plan_bed ran"
