# The active loop (ActiveMapper) against the Robot interface.
opo_add_module(active
  SOURCES src/active_mapper.cpp src/recording_plans.cpp
  PUBLIC_DEPS opo::slam opo::planning)
