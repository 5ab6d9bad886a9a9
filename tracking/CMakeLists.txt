# Camera tracking: frame-to-model ICP with the photometric term and the structural references.
opo_add_module(tracking
  SOURCES src/tracker.cpp src/tracker_config.cpp src/frame_points.cpp src/surfel_model.cpp src/icp.cpp
          src/structural.cpp
  PUBLIC_DEPS opo::perception)
