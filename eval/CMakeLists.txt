# eval depends only on core (DESIGN.md §2).
opo_add_module(eval
  SOURCES src/box_metrics.cpp src/object_eval.cpp src/trajectory_metrics.cpp
  PUBLIC_DEPS opo::core)
