#pragma once

#include <string>

#include "opo/robot/robot_model.h"

namespace opo::test {

inline std::string bundled_robot_path() {
  return std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml";
}

inline RobotModel bundled_robot() { return load_robot_yaml(bundled_robot_path()).value(); }

}  // namespace opo::test
