# ObjectSlam: the per-frame step (track, OctoMap, objects) and recordings mapped with it.
opo_add_module(slam
  SOURCES src/object_slam.cpp src/recording.cpp
  PUBLIC_DEPS opo::tracking opo::mapping opo::datasets)
