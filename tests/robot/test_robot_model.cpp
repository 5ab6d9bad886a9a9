#include "opo/robot/robot_model.h"

#include <gtest/gtest.h>

#include "opo/core/io.h"
#include "robot_test_util.h"

namespace opo {
namespace {

std::string bundled_text() { return read_text_file(test::bundled_robot_path()).value(); }

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << "test fixture: '" << from << "' not in the robot file";
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

// Parses text expected to fail and returns the message.
std::string error_for(const std::string& text) {
  auto r = parse_robot_yaml(text, "robot.yaml");
  EXPECT_FALSE(r.is_ok());
  return r.is_ok() ? "" : r.status().message();
}

TEST(RobotModel, BundledRobotLoads) {
  const RobotModel m = test::bundled_robot();
  EXPECT_EQ(m.name, "wam_diffdrive");
  EXPECT_DOUBLE_EQ(m.arm.dh[0].d_m, 0.345);
  EXPECT_DOUBLE_EQ(m.arm.joint_limits[3].lower_rad, -0.9);
  EXPECT_DOUBLE_EQ(m.camera.intrinsics.fx, 554.254691191187);
  EXPECT_DOUBLE_EQ(m.camera.fov_margin_x_px, 120.0);
  EXPECT_EQ(m.spheres.size(), 14u);
  EXPECT_EQ(m.spheres.front().frame, 1);
  EXPECT_EQ(m.spheres.back().frame, kChassisFrame);
  EXPECT_TRUE(m.validate().is_ok());
}

TEST(RobotModel, RoundTripThroughYaml) {
  const RobotModel m = test::bundled_robot();
  auto back = parse_robot_yaml(robot_to_yaml(m), "roundtrip.yaml");
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_EQ(back->spheres.size(), m.spheres.size());
  EXPECT_LT((back->camera.T_ee_camera.matrix() - m.camera.T_ee_camera.matrix()).norm(), 1e-12);
  for (int k = 0; k < kNumJoints; ++k) EXPECT_DOUBLE_EQ(back->arm.dh[k].alpha_rad, m.arm.dh[k].alpha_rad);
}

TEST(RobotModel, RpyCameraMountAccepted) {
  const std::string t = replace(bundled_text(), "rotation: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]",
                                "rpy: [-1.5707963267948966, 0, -1.5707963267948966]");
  auto r = parse_robot_yaml(t, "robot.yaml");
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  Eigen::Matrix3d expected;
  expected << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  EXPECT_LT((r->camera.T_ee_camera.linear() - expected).norm(), 1e-12);
}

TEST(RobotModel, MissingKey) {
  const std::string e = error_for(replace(bundled_text(), "  max_linear_speed_mps: 0.5\n  max_angular_speed_radps: 1.0\n", ""));
  EXPECT_NE(e.find("missing required key 'max_linear_speed_mps'"), std::string::npos) << e;
  EXPECT_NE(e.find("robot.yaml:"), std::string::npos) << e;
}

TEST(RobotModel, UnknownKey) {
  const std::string e = error_for(replace(bundled_text(), "name: wam_diffdrive", "name: wam_diffdrive\nnmae: typo"));
  EXPECT_NE(e.find("unknown key 'nmae'"), std::string::npos) << e;
  EXPECT_NE(e.find("robot.yaml:4:"), std::string::npos) << e;
  const std::string e2 = error_for(replace(bundled_text(), "{a: 0.0,    alpha: 0.0,", "{a: 0.0, alfa: 1, alpha: 0.0,"));
  EXPECT_NE(e2.find("arm.dh[6].alfa: unknown key 'alfa'"), std::string::npos) << e2;
}

TEST(RobotModel, WrongType) {
  const std::string e = error_for(replace(bundled_text(), "d: 0.345", "d: high"));
  EXPECT_NE(e.find("arm.dh[0].d: expected a number, got 'high'"), std::string::npos) << e;
  const std::string e2 = error_for(replace(bundled_text(), "width: 640", "width: wide"));
  EXPECT_NE(e2.find("camera.intrinsics.width: expected an integer"), std::string::npos) << e2;
}

TEST(RobotModel, SixDhRowsWithSevenLimits) {
  const std::string e = error_for(replace(
      bundled_text(), "    - {a: 0.0,    alpha: 0.0,                 d: 0.06,  theta_offset: 0.0}\n", ""));
  EXPECT_NE(e.find("arm.dh has 6 rows but joint_limits_rad has 7"), std::string::npos) << e;
}

TEST(RobotModel, ZeroRadiusAndBadFrame) {
  const std::string e = error_for(replace(bundled_text(), "center: [0, 0, 0], radius: 0.15", "center: [0, 0, 0], radius: 0"));
  EXPECT_NE(e.find("spheres[0].radius"), std::string::npos) << e;
  EXPECT_NE(e.find("must be positive"), std::string::npos) << e;
  const std::string e2 = error_for(replace(bundled_text(), "{frame: 1, center", "{frame: 9, center"));
  EXPECT_NE(e2.find("spheres[0].frame"), std::string::npos) << e2;
}

TEST(RobotModel, BadLimitsAndMalformedYaml) {
  const std::string e = error_for(replace(bundled_text(), "[-2.6, 2.6]", "[2.6, -2.6]"));
  EXPECT_NE(e.find("arm.joint_limits_rad[0]"), std::string::npos) << e;
  const std::string e2 = error_for("name: x\nchassis: [1, 2\n");
  EXPECT_NE(e2.find("YAML syntax error"), std::string::npos) << e2;
  const std::string e3 = error_for(replace(bundled_text(), "rotation: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]", "rotation: [[1, 1, 0], [0, 1, 0], [0, 0, 1]]"));
  EXPECT_NE(e3.find("not a rotation matrix"), std::string::npos) << e3;
  auto missing = load_robot_yaml("/nonexistent/robot.yaml");
  ASSERT_FALSE(missing.is_ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
}

TEST(RobotModel, JointLimitCheck) {
  const RobotModel m = test::bundled_robot();
  JointVector q = JointVector::Zero();
  EXPECT_TRUE(m.within_joint_limits(q));
  q[3] = -1.0;
  EXPECT_FALSE(m.within_joint_limits(q));
}

}  // namespace
}  // namespace opo
