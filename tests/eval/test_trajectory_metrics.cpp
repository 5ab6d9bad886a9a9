#include "opo/eval/trajectory_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "opo/core/geometry.h"

namespace opo {
namespace {

constexpr double kExact = 1e-9;

std::vector<Eigen::Isometry3d> spiral(int n, std::vector<double>* t) {
  std::vector<Eigen::Isometry3d> out;
  for (int i = 0; i < n; ++i) {
    const double a = 0.1 * i;
    out.push_back(make_pose(Eigen::Vector3d(2 * std::cos(a), 2 * std::sin(a), 0.02 * i), so3_exp({0.1, 0.2, a})));
    t->push_back(0.1 * i);
  }
  return out;
}

TEST(Umeyama, RecoversAKnownRigidTransform) {
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::Vector3d> from, to;
  const Eigen::Isometry3d T = make_pose({0.5, -1.0, 2.0}, so3_exp({0.3, -0.7, 1.9}));
  for (int i = 0; i < 50; ++i) {
    from.emplace_back(g(rng), g(rng), g(rng));
    to.push_back(T * from.back());
  }
  const Eigen::Isometry3d U = umeyama_rigid(from, to);
  EXPECT_LT((U.matrix() - T.matrix()).norm(), kExact);
}

TEST(Ate, ZeroForARigidlyMovedCopyAndKnownForAnOffset) {
  std::vector<double> t;
  const auto gt = spiral(100, &t);
  std::vector<Eigen::Isometry3d> est;
  const Eigen::Isometry3d W = make_pose({3, 1, -2}, so3_exp({0, 0, 2.0}));  // another world frame
  for (const auto& T : gt) est.push_back(W * T);
  auto r = absolute_trajectory_error(t, gt, t, est);
  ASSERT_TRUE(r.is_ok());
  EXPECT_EQ(r->pairs, 100);
  EXPECT_LT(r->rmse_m, 1e-9);
  // Alternating +-5 cm along z: the alignment cannot remove it (zero mean), so every error is 5 cm.
  for (std::size_t i = 0; i < est.size(); ++i)
    est[i] = W * make_pose(gt[i].translation() + Eigen::Vector3d(0, 0, i % 2 ? 0.05 : -0.05), gt[i].linear());
  r = absolute_trajectory_error(t, gt, t, est);
  ASSERT_TRUE(r.is_ok());
  EXPECT_NEAR(r->rmse_m, 0.05, 1e-4);
  EXPECT_NEAR(r->median_m, 0.05, 1e-4);
  EXPECT_NEAR(r->max_m, 0.05, 1e-3);
}

TEST(Ate, AssociatesByTimestampAndRejectsDisjointStamps) {
  std::vector<double> t;
  const auto gt = spiral(50, &t);
  std::vector<double> shifted;
  for (double x : t) shifted.push_back(x + 0.01);  // within 0.02 s
  auto r = absolute_trajectory_error(t, gt, shifted, gt);
  ASSERT_TRUE(r.is_ok());
  EXPECT_EQ(r->pairs, 50);
  std::vector<double> far;
  for (double x : t) far.push_back(x + 100.0);
  EXPECT_FALSE(absolute_trajectory_error(t, gt, far, gt).is_ok());
}

TEST(Rpe, ConstantYawDriftGivesItsRatePerInterval) {
  std::vector<double> t;
  const auto gt = spiral(101, &t);
  std::vector<Eigen::Isometry3d> est;
  // Each 0.1 s the estimated world turns 0.1 degree more about z: the relative-motion error
  // over 1 s is a rotation by exactly 1 degree (conjugated by the true pose).
  for (std::size_t i = 0; i < gt.size(); ++i)
    est.push_back(make_pose(Eigen::Vector3d::Zero(), so3_exp({0, 0, 0.1 * M_PI / 180 * i})) * gt[i]);
  const RpeResult r = relative_pose_error(t, gt, t, est, 1.0);
  EXPECT_EQ(r.pairs, 91);
  EXPECT_NEAR(r.rot_rmse_deg, 1.0, 1e-6);  // 10 steps per second
}

}  // namespace
}  // namespace opo
