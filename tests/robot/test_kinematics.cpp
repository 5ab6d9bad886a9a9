#include "opo/robot/kinematics.h"

#include <gtest/gtest.h>

#include <random>

#include "opo/core/geometry.h"
#include "robot_test_util.h"

namespace opo {
namespace {

// Central differences with h = 1e-6 on O(1) quantities: truncation ~1e-12, round-off ~1e-10.
constexpr double kFdStep = 1e-6;
constexpr double kJacobianTol = 1e-7;
constexpr int kRandomConfigs = 300;

RobotConfig random_config(std::mt19937& rng, const RobotModel& robot) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RobotConfig c;
  c[0] = 5.0 * u(rng);
  c[1] = 5.0 * u(rng);
  c[2] = kPi * u(rng);
  for (int k = 0; k < kNumJoints; ++k) {
    const auto& l = robot.arm.joint_limits[k];
    c[3 + k] = l.lower_rad + 0.5 * (u(rng) + 1.0) * (l.upper_rad - l.lower_rad);
  }
  return c;
}

TEST(Kinematics, EndFrameAtZeroIsStraightUp) {
  const Kinematics kin(test::bundled_robot());
  const KinematicState s = kin.compute(RobotConfig::Zero());
  EXPECT_LT((s.frame(7).translation() - Eigen::Vector3d(0, 0, 1.255)).norm(), 1e-12);
  EXPECT_LT((s.frame(1).translation() - Eigen::Vector3d(0, 0, 0.345)).norm(), 1e-12);
}

TEST(Kinematics, DesignCameraExample) {
  // docs/design.md "Robot": q = (1.59, 0, 0, 0.17, 0, 0, 0) -> camera at about (0.011, 0.093, 1.323),
  // looking along +y, pitched down about 9.7 degrees.
  const Kinematics kin(test::bundled_robot());
  RobotConfig c = RobotConfig::Zero();
  c[3] = 1.59;
  c[6] = 0.17;
  const Eigen::Isometry3d T = kin.compute(c).T_world_camera;
  EXPECT_NEAR(T.translation().x(), 0.011, 2e-3);
  EXPECT_NEAR(T.translation().y(), 0.093, 2e-3);
  EXPECT_NEAR(T.translation().z(), 1.323, 2e-3);
  const Eigen::Vector3d forward = T.linear().col(2);
  EXPECT_GT(forward.y(), 0.98);
  const double pitch_down_deg = std::asin(-forward.z()) * 180.0 / kPi;
  EXPECT_NEAR(pitch_down_deg, 9.7, 0.2);
  EXPECT_LT((kin.camera_pose(c).matrix() - T.matrix()).norm(), 1e-12);
}

TEST(Kinematics, ChassisPoseMovesEverything) {
  const Kinematics kin(test::bundled_robot());
  RobotConfig c = RobotConfig::Zero();
  const KinematicState s0 = kin.compute(c);
  c[0] = 1.0;
  c[1] = 2.0;
  c[2] = kPi / 2;
  const KinematicState s1 = kin.compute(c);
  const Eigen::Isometry3d T = se2_to_se3(1.0, 2.0, kPi / 2);
  EXPECT_LT(((T * s0.T_world_camera).matrix() - s1.T_world_camera.matrix()).norm(), 1e-12);
  for (std::size_t i = 0; i < s0.sphere_centers_world.size(); ++i) {
    EXPECT_LT((T * s0.sphere_centers_world[i] - s1.sphere_centers_world[i]).norm(), 1e-12);
  }
}

TEST(Kinematics, JacobiansMatchFiniteDifferences) {
  const RobotModel robot = test::bundled_robot();
  const Kinematics kin(robot);
  std::mt19937 rng(1234);
  double worst = 0.0;
  for (int trial = 0; trial < kRandomConfigs; ++trial) {
    const RobotConfig c = random_config(rng, robot);
    const KinematicState s = kin.compute(c, true);
    FrameJacobian fd_cam;
    std::vector<PointJacobian> fd_spheres(robot.spheres.size());
    std::vector<FrameJacobian> fd_frames(kNumJoints + 1);
    for (int j = 0; j < kConfigDim; ++j) {
      RobotConfig cp = c, cm = c;
      cp[j] += kFdStep;
      cm[j] -= kFdStep;
      const KinematicState sp = kin.compute(cp), sm = kin.compute(cm);
      auto twist = [&](const Eigen::Isometry3d& Tp, const Eigen::Isometry3d& Tm) {
        Eigen::Matrix<double, 6, 1> t;
        t.head<3>() = (Tp.translation() - Tm.translation()) / (2 * kFdStep);
        t.tail<3>() = so3_log(Tp.linear() * Tm.linear().transpose()) / (2 * kFdStep);
        return t;
      };
      fd_cam.col(j) = twist(sp.T_world_camera, sm.T_world_camera);
      for (int f = 0; f <= kNumJoints; ++f) fd_frames[f].col(j) = twist(sp.frame(f), sm.frame(f));
      for (std::size_t i = 0; i < robot.spheres.size(); ++i) {
        fd_spheres[i].col(j) =
            (sp.sphere_centers_world[i] - sm.sphere_centers_world[i]) / (2 * kFdStep);
      }
    }
    const double e_cam = (fd_cam - s.J_camera).cwiseAbs().maxCoeff();
    EXPECT_LT(e_cam, kJacobianTol) << "camera, trial " << trial;
    worst = std::max(worst, e_cam);
    for (int f = 0; f <= kNumJoints; ++f) {
      const FrameJacobian J = kin.frame_jacobian(s, f, s.frame(f).translation());
      const double e = (fd_frames[f] - J).cwiseAbs().maxCoeff();
      EXPECT_LT(e, kJacobianTol) << "frame " << f << ", trial " << trial;
      worst = std::max(worst, e);
    }
    for (std::size_t i = 0; i < robot.spheres.size(); ++i) {
      const double e = (fd_spheres[i] - s.J_spheres[i]).cwiseAbs().maxCoeff();
      EXPECT_LT(e, kJacobianTol) << "sphere " << i << ", trial " << trial;
      worst = std::max(worst, e);
    }
  }
  RecordProperty("worst_abs_error", std::to_string(worst));
}

TEST(Kinematics, TwistConfigDerivativeMatchesFiniteDifferences) {
  const RobotModel robot = test::bundled_robot();
  const Kinematics kin(robot);
  std::mt19937 rng(77);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const RobotConfig c = random_config(rng, robot);
    RobotConfig rate;
    for (int i = 0; i < kConfigDim; ++i) rate[i] = n(rng);
    const KinematicState s = kin.compute(c);
    const FrameJacobian D =
        kin.twist_config_derivative(s, kNumJoints, s.T_world_camera.translation(), rate);
    FrameJacobian fd;
    for (int j = 0; j < kConfigDim; ++j) {
      RobotConfig cp = c, cm = c;
      cp[j] += kFdStep;
      cm[j] -= kFdStep;
      const KinematicState sp = kin.compute(cp), sm = kin.compute(cm);
      const Eigen::Matrix<double, 6, 1> Vp = kin.frame_jacobian(sp, kNumJoints, sp.T_world_camera.translation()) * rate;
      const Eigen::Matrix<double, 6, 1> Vm = kin.frame_jacobian(sm, kNumJoints, sm.T_world_camera.translation()) * rate;
      fd.col(j) = (Vp - Vm) / (2 * kFdStep);
    }
    EXPECT_LT((fd - D).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial;
  }
}

TEST(Kinematics, WristCentreSphereIsFixedInTheCamera) {
  const Kinematics kin(test::bundled_robot());
  const std::vector<bool> fixed = spheres_fixed_in_camera(kin);
  ASSERT_EQ(fixed.size(), 14u);
  // Sphere 8 sits at (0, 0, 0.3) in frame 4: the wrist centre, where joints 5-7 intersect.
  for (std::size_t k = 0; k < fixed.size(); ++k) EXPECT_EQ(fixed[k], k == 8) << "sphere " << k;
}

TEST(Kinematics, DhTransformMatchesProductOfElementaryTransforms) {
  const DhRow row{0.045, -kPi / 2, 0.55, 0.1};
  const double q = 0.7;
  const Eigen::Isometry3d expected =
      Eigen::Isometry3d(Eigen::AngleAxisd(q + 0.1, Eigen::Vector3d::UnitZ())) *
      Eigen::Translation3d(0, 0, 0.55) * Eigen::Translation3d(0.045, 0, 0) *
      Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitX());
  EXPECT_LT((dh_transform(row, q).matrix() - expected.matrix()).norm(), 1e-12);
}

}  // namespace
}  // namespace opo
