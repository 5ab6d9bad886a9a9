// The shipped presets (config/*.yaml) as the tests' configurations, so a test runs what the
// commands run.
#pragma once

#include <stdexcept>
#include <string>

#include "opo/sim/closed_loop.h"

namespace opo::test {

inline SimConfig sim_preset() {
  SimConfig c;
  for (const char* preset : {"/config/wheeled_robot.yaml", "/config/sim.yaml"})
    if (Status s = load_config_file(std::string(OPO_SOURCE_DIR) + preset, &c); !s) throw std::runtime_error(s.message());
  return c;
}

// The simulator's tracking without the structural references: odometry prior and ICP only.
inline TrackerConfig odometry_tracking() {
  TrackerConfig t = sim_preset().slam.tracking;
  t.manhattan_sigma_rad = 0.0;
  t.manhattan_walls_only = false;
  t.manhattan_process_sigma_rad = 0.0;
  t.wall_position = false;
  return t;
}

}  // namespace opo::test
