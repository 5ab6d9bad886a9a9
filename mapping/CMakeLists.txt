opo_add_module(mapping
  SOURCES src/occupancy_map.cpp src/object_map.cpp src/object_sdf.cpp src/offline_mapper.cpp src/tracker.cpp src/object_landmarks.cpp
  PUBLIC_DEPS opo::datasets
  PRIVATE_DEPS octomap Ceres::ceres)
