# The simulator's preset (opo sim loads it first; --config FILE goes over it). Only the values
# that differ from the built-in defaults (config/tum_rgbd.yaml) are listed; an opo sim run's
# config_used.yaml lists every key. Sections: slam, planner, active, sim.
slam:
  min_depth_m: 0.5              # the simulated Kinect's range
  max_depth_m: 8.0
  octomap:
    resolution_m: 0.05
    max_range_m: 5.0
    pixel_stride: 4             # 19 200 rays per frame: the room is covered within a few frames
  objects:
    association_distance_m: 0.25  # same-label neighbours (chairs) stay apart
    min_observations: 5
    cluster_gap_m: 0.5            # partial early boxes underestimate extents
    sdf_voxel_m: 0.04             # room-sized objects (a bed, an SUV): 8x fewer voxels
    sdf_truncation_m: 0.1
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
    wall_position: true
    wall_position_process_floor_m: 1e-3   # per frame: the odometry's 2 % of a step of up to 5 cm
