#!/usr/bin/env bash
# The main job on the bundled data: closed-loop active object mapping in the simulated bedroom
# (bed, desk + chair, two nightstands) with the optimised whole-body method and with the paper's
# orbiting baseline, run side by side, then the paper's Tables 1-3 for this run.
set -euo pipefail
BUILD_DIR=${1:-build}
OPO="$BUILD_DIR/bin/opo"
OUT=out/demo
mkdir -p "$OUT"
echo "demo: opo sim --scene bedroom --method both --out $OUT (both methods in parallel, a few minutes)" >&2
start=$(date +%s)
"$OPO" sim --scene bedroom --method both --out "$OUT"
echo
echo "demo: finished in $(( $(date +%s) - start )) s."
echo "  $OUT/report.md         Tables 1-3 (objects, travel and time, localisation: ours vs orbiting, the paper's numbers beside them), per object"
echo "  $OUT/bedroom_top.png   top view: true boxes, both methods' boxes and paths"
echo "  $OUT/opo/, $OUT/orbit/ metrics.json, objects.json, trajectory.tum, ground_truth.tum, odometry.tum, frames.csv, config_used.yaml, map.png, octomap.bt"
