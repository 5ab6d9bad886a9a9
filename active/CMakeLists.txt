# The active loop (ActiveMapper) against the Robot interface.
opo_add_module(active
  SOURCES src/active_mapper.cpp
  PUBLIC_DEPS opo::slam opo::planning)
