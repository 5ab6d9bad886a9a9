opo_add_module(mapping
  SOURCES src/occupancy_map.cpp
  PUBLIC_DEPS opo::perception
  PRIVATE_DEPS octomap)
