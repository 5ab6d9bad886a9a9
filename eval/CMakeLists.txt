# Metrics: boxes, object maps and trajectories against ground truth, and simulator runs.
opo_add_module(eval
  SOURCES src/box_metrics.cpp src/object_eval.cpp src/trajectory_metrics.cpp src/sim_metrics.cpp src/recording_metrics.cpp
    src/batch.cpp src/batch_summary.cpp
  PUBLIC_DEPS opo::sim
  PRIVATE_DEPS Boost::headers)
