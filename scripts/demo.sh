#!/usr/bin/env bash
# The main job on the bundled data. Until the simulator lands this is the most complete job:
# forward kinematics of the bundled robot in the authors' orbiting posture, and the image box
# of an object (the bedroom bed's ellipsoid) seen from that camera.
set -euo pipefail
BUILD_DIR=${1:-build}
OPO="$BUILD_DIR/bin/opo"
OUT=out/demo
mkdir -p "$OUT"

ROBOT=robot/config/wam_diffdrive.yaml
BASE="0 0 0"
JOINTS="1.5707963 0 0 0.3 0 0 0"   # camera to the robot's left, about 17 degrees down
echo "demo: forward kinematics of $ROBOT at base ($BASE), joints ($JOINTS)" >&2
"$OPO" fk --robot "$ROBOT" --base "$BASE" --joints "$JOINTS" --out "$OUT/fk.json"
CAMERA=$("$OPO" fk --robot "$ROBOT" --base "$BASE" --joints "$JOINTS" --format pose)
echo "demo: camera pose (tx ty tz qx qy qz qw): $CAMERA" >&2

# The bed (2.04 x 2.00 x 1.26 m) centred 2.4 m to the robot's left.
ELLIPSOID="0 2.4 0.63 0 0 0 1 1.02 1.00 0.63"
echo "demo: projecting the bed ellipsoid ($ELLIPSOID) into that camera" >&2
"$OPO" project --intrinsics "554.254691191187 554.254691191187 320.5 240.5" \
  --camera "$CAMERA" --ellipsoid "$ELLIPSOID" > "$OUT/project.json.tmp"
mv "$OUT/project.json.tmp" "$OUT/project.json"

echo "demo: image box of the bed [xmin, ymin, xmax, ymax]: $(cat "$OUT/project.json")"
echo "demo: the planner's FOV box is [120, 90, 520, 390]; a box beyond it means the bed is not"
echo "      completely in view from this pose, which is what 'opo plan' will fix."
echo "demo: outputs in $OUT/: fk.json (camera, 8 frames, 14 spheres), project.json"
