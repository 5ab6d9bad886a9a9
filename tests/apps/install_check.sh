#!/usr/bin/env bash
# cmake --install into a temporary prefix, then the installed opo, run from elsewhere, finds its
# data in <prefix>/share/opo (not the source tree) and plans, maps and describes a scene with it.
# Usage: install_check.sh BUILD_DIR
set -euo pipefail
build=$1
prefix=$(mktemp -d /tmp/opo_install_XXXXXX)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" > "$prefix/install.log"
compgen -G "$prefix/lib*/libopo_core.*" > /dev/null || { echo "install_check: libopo_core (static or shared) not installed" >&2; exit 1; }
for f in bin/opo include/opo/core/status.h include/opo/apps/cli.h \
         share/opo/config/tum_rgbd.yaml share/opo/robot/config/wam_diffdrive.yaml \
         share/opo/datasets/scenes/bedroom.yaml share/opo/datasets/tum_fr3_cabinet/rgb.txt; do
  [ -e "$prefix/$f" ] || { echo "install_check: $f not installed" >&2; exit 1; }
done
[ ! -e "$prefix/share/opo/datasets/src" ] || { echo "install_check: the datasets module's code was installed as data" >&2; exit 1; }
cd "$prefix"
unset OPO_DATA_DIR
"$prefix/bin/opo" --log-level debug plan --object "0 0 0.63 0 2.04 2.00 1.26" --out "$prefix/plan" 2> "$prefix/plan.log" > /dev/null
grep -q "data from install: $prefix/share/opo/config" "$prefix/plan.log" || { echo "install_check: data not from the install" >&2; cat "$prefix/plan.log" >&2; exit 1; }
[ -f "$prefix/plan/plan.json" ] || { echo "install_check: no plan.json" >&2; exit 1; }
"$prefix/bin/opo" sim --scene bedroom --describe > "$prefix/describe.txt" 2>&1
grep -q "share/opo/datasets/scenes/bedroom.yaml" "$prefix/describe.txt" || { echo "install_check: bedroom not from the install" >&2; cat "$prefix/describe.txt" >&2; exit 1; }
"$prefix/bin/opo" map --dataset "$prefix/share/opo/datasets/tum_fr3_cabinet" --use-groundtruth-poses --out "$prefix/map" > /dev/null 2>&1
[ -f "$prefix/map/objects.json" ] || { echo "install_check: opo map from the install wrote no objects.json" >&2; exit 1; }
# OPO_DATA_DIR wins over the install; a missing one is named.
if OPO_DATA_DIR=/nonexistent "$prefix/bin/opo" plan --object "0 0 0.63 0 2.04 2.00 1.26" --out "$prefix/plan2" 2> "$prefix/env.log"; then
  echo "install_check: OPO_DATA_DIR=/nonexistent was not used" >&2; exit 1
fi
grep -q "/nonexistent/robot/config/wam_diffdrive.yaml" "$prefix/env.log" || { cat "$prefix/env.log" >&2; exit 1; }
echo "install_check: the installed opo runs on its installed data"
