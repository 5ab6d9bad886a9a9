# The simulator's preset (opo sim loads config/wheeled_robot.yaml, the simulated robot's
# tracking, then this; --config FILE goes over both). Only the values that differ from the
# built-in defaults (config/tum_rgbd.yaml) are listed; an opo sim run's config_used.yaml lists
# every key. Sections: slam, planner, active, sim.
slam:
  min_depth_m: 0.5              # the simulated Kinect's range
  max_depth_m: 8.0
  octomap:
    resolution_m: 0.05
    max_range_m: 5.0
    pixel_stride: 4             # 19 200 rays per frame: the room is covered within a few frames
    fuse_colour: false          # the simulator's runs export no coloured map
  objects:
    association_distance_m: 0.25  # same-label neighbours (chairs) stay apart
    min_observations: 5
    cluster_gap_m: 0.5            # partial early boxes underestimate extents
    sdf_voxel_m: 0.04             # room-sized objects (a bed, an SUV): 8x fewer voxels
    sdf_truncation_m: 0.1
