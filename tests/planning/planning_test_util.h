#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <string>

#include "opo/planning/factors.h"
#include "opo/planning/planner.h"

namespace opo::test {

inline std::shared_ptr<const Kinematics> bundled_kinematics() {
  static auto kin = std::make_shared<const Kinematics>(
      load_robot_yaml(std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml").value());
  return kin;
}

inline GravityBox make_box(double x, double y, double l, double w, double h, double yaw = 0.0) {
  GravityBox b;
  b.center = {x, y, 0.5 * h};
  b.extent = {l, w, h};
  b.yaw_rad = yaw;
  return b;
}

inline std::shared_ptr<PlanningContext> make_context(const GravityBox& box,
                                                     PlannerConfig cfg = PlannerConfig()) {
  auto ctx = std::make_shared<PlanningContext>();
  ctx->kinematics = bundled_kinematics();
  const ObservationTarget t = ObservationTarget::from_box(box);
  ctx->target = t.ellipsoid;
  ctx->target_box = t.box;
  const auto& cam = ctx->kinematics->robot().camera;
  ctx->fov = fov_box(cam.intrinsics, cam.fov_margin_x_px, cam.fov_margin_y_px);
  ctx->config = cfg;
  return ctx;
}

}  // namespace opo::test
