# The quick fidelity preset (opo sim/eval --fidelity quick), read over config/sim.yaml: half the
# camera's resolution and frame rate, for fast iteration only. Every output it produces is
# labelled "fidelity: quick"; no figure in docs/results.md comes from it.
sim:
  fidelity: quick
  image_scale: 0.5              # 320 x 240, intrinsics and FOV margins halved
  executor:
    frame_rate_hz: 5
slam:
  octomap:
    pixel_stride: 2             # the same 19 200 rays per frame as the full preset
  tracking:
    level_stride: [8, 4, 2]     # the same pixel spacing on the scene as the full preset
