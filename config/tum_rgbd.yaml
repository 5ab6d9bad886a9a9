# The recordings' preset (opo map loads it first; --config FILE goes over it): TUM RGB-D
# keyframes (about 0.7 s apart) without odometry, a Kinect's range. These are the built-in
# defaults, listed for reference; an opo map run's config_used.yaml lists every key.
slam:
  track: true
  min_depth_m: 0.3
  max_depth_m: 8.0
  octomap:
    resolution_m: 0.05
    max_range_m: 5.0
    pixel_stride: 2
    fuse_colour: true
  objects:
    voxel_m: 0.02
    association_distance_m: 0.6
    min_observations: 3
    cluster_gap_m: 0.3
  tracking:
    max_range_m: 5.0
    gate_m: [0.30, 0.15, 0.07, 0.035]
    level_stride: [16, 8, 8, 4]
    level_search_radius: [5, 5, 5, 5]
    photometric_weight: 1.0
