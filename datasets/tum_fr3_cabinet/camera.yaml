# TUM RGB-D fr3 intrinsics (no distortion), depth PNG units per metre.
fx: 535.4
fy: 539.2
cx: 320.1
cy: 247.6
width: 640
height: 480
depth_scale: 5000
