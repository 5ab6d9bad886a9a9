# The paper's platform: differential-drive chassis + Barrett WAM 7-DOF arm + Kinect v1 on the
# wrist (docs/design.md "Robot"). Units: metres, radians, seconds. Schema: README.md "Robot YAML".
name: wam_diffdrive
chassis:
  type: diff_drive
  T_base_arm: {xyz: [0, 0, 0], rpy: [0, 0, 0]}   # arm base in the chassis frame (floor level)
  max_linear_speed_mps: 0.5
  max_angular_speed_radps: 1.0
  footprint_radius_m: 0.3
arm:
  dh:                        # T_k = Rz(q_k + theta_offset) Tz(d) Tx(a) Rx(alpha)
    - {a: 0.0,    alpha: -1.5707963267948966, d: 0.345, theta_offset: 0.0}
    - {a: 0.0,    alpha: 1.5707963267948966,  d: 0.0,   theta_offset: 0.0}
    - {a: 0.045,  alpha: -1.5707963267948966, d: 0.55,  theta_offset: 0.0}
    - {a: -0.045, alpha: 1.5707963267948966,  d: 0.0,   theta_offset: 0.0}
    - {a: 0.0,    alpha: -1.5707963267948966, d: 0.3,   theta_offset: 0.0}
    - {a: 0.0,    alpha: 1.5707963267948966,  d: 0.0,   theta_offset: 0.0}
    - {a: 0.0,    alpha: 0.0,                 d: 0.06,  theta_offset: 0.0}
  joint_limits_rad:
    - [-2.6, 2.6]
    - [-1.985, 1.985]
    - [-2.8, 2.8]
    - [-0.9, 3.1416]
    - [-4.55, 1.25]
    - [-1.5708, 1.5708]
    - [-3.0, 3.0]
  max_joint_speed_radps: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
camera:
  T_ee_camera: {xyz: [0.02, -0.013, 0.07], rotation: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
  intrinsics: {fx: 554.254691191187, fy: 554.254691191187, cx: 320.5, cy: 240.5, width: 640, height: 480}
  fov_margin_px: [120, 90]
  # What the SLAM front end tolerates is image motion (docs/planner.md "Timing"): rotation moves
  # every pixel by fx * |w| px/s; translation moves the viewed target's image by about
  # fx * |v| / d px/s, d the camera's distance to its box. 277 px/s = fx * 0.5 rad/s: each moves
  # the target's image at most as fast as the angular limit does (4 px in a 15 ms exposure).
  max_linear_speed_mps: 1.0        # the cap, and the limit without a viewed target
  max_angular_speed_radps: 0.5
  max_target_image_speed_pxps: 277
spheres:                           # frame: chassis, arm_base or 1..7 (frame after DH row k)
  # Arm: the authors' released configuration (9 spheres).
  - {frame: 1, center: [0, 0, 0], radius: 0.15}
  - {frame: 2, center: [0, 0, 0.2], radius: 0.06}
  - {frame: 2, center: [0, 0, 0.3], radius: 0.06}
  - {frame: 2, center: [0, 0, 0.4], radius: 0.06}
  - {frame: 2, center: [0, 0, 0.5], radius: 0.06}
  - {frame: 3, center: [0, 0, 0], radius: 0.06}
  - {frame: 4, center: [0, 0, 0.1], radius: 0.06}
  - {frame: 4, center: [0, 0, 0.2], radius: 0.06}
  - {frame: 4, center: [0, 0, 0.3], radius: 0.06}
  # Chassis: a 0.3 m disc footprint, about 0.25 m tall, covered by a centre sphere and a ring.
  - {frame: chassis, center: [0, 0, 0.15], radius: 0.18}
  - {frame: chassis, center: [0.18, 0, 0.12], radius: 0.12}
  - {frame: chassis, center: [-0.18, 0, 0.12], radius: 0.12}
  - {frame: chassis, center: [0, 0.18, 0.12], radius: 0.12}
  - {frame: chassis, center: [0, -0.18, 0.12], radius: 0.12}
