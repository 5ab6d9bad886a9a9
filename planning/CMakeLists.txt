opo_add_module(planning
  SOURCES
    src/trajectory.cpp src/planner_config.cpp src/factors.cpp src/fcl_sphere_plane.cpp
    src/distance_field.cpp src/octomap_io.cpp src/timing.cpp src/plan_metrics.cpp
    src/planner.cpp src/plan_io.cpp src/approach_path.cpp
  PUBLIC_DEPS opo::robot
  PRIVATE_DEPS Ceres::ceres fcl octomap)
