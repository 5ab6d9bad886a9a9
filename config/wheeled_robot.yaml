# Tracking for a wheeled robot's recording with odometry at video rate: camera poses from the
# chassis odometry and the arm encoders through the robot model in odometry.txt (the TUM
# layout), as a mobile manipulator or opo sim --save-frames records them. The simulator's robot
# is one: opo sim loads this before config/sim.yaml. For a recording:
#   opo map --dataset DIR --config config/wheeled_robot.yaml --out OUT
# Requires the world's z axis vertical and the first pose exact in height, roll and pitch
# (planar_correction), as groundtruth.txt's first pose or a level start gives it.
slam:
  tracking:
    # A good odometry prior at video rate (10 Hz, the prediction within millimetres): three
    # levels with small gates and search windows, surfels frozen after 10 observations, the
    # points' information capped at one point's against the prior (the odometry, not the ICP's
    # noise, carries the motion the geometry does not pin down).
    gate_m: [0.10, 0.05, 0.03]
    level_stride: [16, 8, 4]
    level_search_radius: [2, 2, 1]
    iterations_per_level: 6
    max_surfel_weight: 10
    mature_guard_m: 0.06
    prior_effective_points: 1
    planar_correction: true       # wheeled base on a flat floor, exact arm encoders
    noise_coeff_per_m: 2.5e-3     # motion blur makes moving frames noisier than the static 1.4e-3 z^2
    # Structural yaw from the walls, Kalman-weighted (process noise: the odometry's yaw noise
    # per frame), and the walls' offsets as the x, y reference (docs/tracking.md).
    manhattan_sigma_rad: 0.005
    manhattan_walls_only: true
    manhattan_process_sigma_rad: 4e-4
    # A wall's points do not err independently (the depth noise and the mesh's faces are
    # correlated along the wall): its measurement counts as 1/16 of its points, for the yaw and
    # the walls' offsets alike (docs/tracking.md).
    manhattan_info_inflation: 16
    wall_position: true
    wall_position_process_floor_m: 1e-3   # per frame: the odometry's 2 % of a step of up to 5 cm
