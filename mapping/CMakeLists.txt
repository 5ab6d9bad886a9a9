# The maps: OctoMap occupancy, object map with per-object SDF models.
opo_add_module(mapping
  SOURCES src/occupancy_map.cpp src/object_map.cpp src/object_sdf.cpp src/mapping_config.cpp
  PUBLIC_DEPS opo::perception
  PRIVATE_DEPS octomap)
