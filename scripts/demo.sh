#!/usr/bin/env bash
# The main job on the bundled data (until the simulator lands): plan where to look at the
# bedroom bed (2.04 x 2.00 x 1.26 m) with the optimised whole-body method and with the paper's
# orbiting baseline, on the bundled robot, and compare the plans.
set -euo pipefail
BUILD_DIR=${1:-build}
OPO="$BUILD_DIR/bin/opo"
OUT=out/demo
ROBOT=robot/config/wam_diffdrive.yaml
BED="0 0 0.63 0 2.04 2.00 1.26"   # x y z yaw l w h
mkdir -p "$OUT"

echo "demo: robot $ROBOT; forward kinematics in the authors' orbiting posture -> $OUT/fk.json" >&2
"$OPO" fk --robot "$ROBOT" --joints "1.5707963 0 0 0.3 0 0 0" --out "$OUT/fk.json"

for method in opo orbit; do
  echo "demo: planning the bed observation with method '$method' (240 states)" >&2
  "$OPO" plan --robot "$ROBOT" --object "$BED" --method "$method" --out "$OUT/plan_$method" \
    > "$OUT/plan_$method.txt"
  cat "$OUT/plan_$method.txt"
done

echo
echo "demo: outputs in $OUT/:"
echo "  plan_opo/ and plan_orbit/: plan.json (states, timing, metrics, solver), camera.tum,"
echo "  plan.png (top view + per-state completeness / self-observation / camera speed),"
echo "  config_used.yaml; fk.json (camera, frames, spheres)"
