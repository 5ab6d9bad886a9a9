// Floor estimate: synthetic rooms with a known floor, table tops larger than the visible floor,
// walls, noise and a tilted frame; the levelling transform puts the floor at z = 0.
#include <gtest/gtest.h>

#include <random>

#include "opo/perception/floor.h"

namespace opo {
namespace {

constexpr double kTiltTolDeg = 0.3;     // least squares over thousands of noisy points
constexpr double kHeightTolM = 0.005;
constexpr double kNoiseM = 0.005;

// Points on a rectangle of the plane z = h (sizes in m, spacing 2 cm), with noise.
void add_patch(std::vector<Eigen::Vector3d>* pts, double x0, double y0, double sx, double sy, double h, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, kNoiseM);
  for (double x = x0; x < x0 + sx; x += 0.02)
    for (double y = y0; y < y0 + sy; y += 0.02) pts->push_back({x, y, h + n(rng)});
}

void add_wall(std::vector<Eigen::Vector3d>* pts, double x, double y0, double y1, double z1, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, kNoiseM);
  for (double y = y0; y < y1; y += 0.02)
    for (double z = 0.0; z < z1; z += 0.02) pts->push_back({x + n(rng), y, z});
}

std::vector<Eigen::Vector3d> transformed(const std::vector<Eigen::Vector3d>& pts, const Eigen::Isometry3d& T) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : pts) out.push_back(T * p);
  return out;
}

// A room: a 2 x 1 m patch of floor in view, a 2.5 x 1.2 m table top at 0.75 m (more points than
// the floor), a wall.
std::vector<Eigen::Vector3d> room(std::mt19937& rng) {
  std::vector<Eigen::Vector3d> pts;
  add_patch(&pts, 0.0, 0.0, 2.0, 1.0, 0.0, rng);
  add_patch(&pts, 0.0, 1.2, 2.5, 1.2, 0.75, rng);
  add_wall(&pts, 3.0, 0.0, 3.0, 2.0, rng);
  return pts;
}

TEST(Floor, TheLowestPlaneWinsOverALargerTableTop) {
  std::mt19937 rng(3);
  const auto pts = room(rng);
  auto f = estimate_floor(pts, FloorConfig());
  ASSERT_TRUE(f.is_ok()) << f.status().message();
  EXPECT_LE(f->tilt_deg, kTiltTolDeg);
  EXPECT_NEAR(f->height_m, 0.0, kHeightTolM);
  EXPECT_EQ(f->points_below, 0);
}

TEST(Floor, ATiltedShiftedFrameIsLevelled) {
  std::mt19937 rng(5);
  const auto truth = room(rng);
  // The recording's frame: tilted by 25 deg about a horizontal axis, floor 1.2 m below.
  Eigen::Isometry3d T_rec_true = Eigen::Isometry3d::Identity();
  T_rec_true.linear() = Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  T_rec_true.translation() = Eigen::Vector3d(0.3, -0.2, -1.2);
  const auto rec = transformed(truth, T_rec_true);
  auto f = estimate_floor(rec, FloorConfig());
  ASSERT_TRUE(f.is_ok()) << f.status().message();
  EXPECT_NEAR(f->tilt_deg, 25.0, kTiltTolDeg);
  // Levelled, the floor's points lie at z = 0 and the table's at 0.75 m.
  const Eigen::Isometry3d L = levelling_transform(*f, true);
  std::mt19937 rng2(5);
  std::vector<Eigen::Vector3d> floor_pts, table_pts;
  add_patch(&floor_pts, 0.0, 0.0, 2.0, 1.0, 0.0, rng2);
  add_patch(&table_pts, 0.0, 1.2, 2.5, 1.2, 0.75, rng2);
  double floor_z = 0, table_z = 0;
  for (const auto& p : floor_pts) floor_z += (L * (T_rec_true * p)).z() / floor_pts.size();
  for (const auto& p : table_pts) table_z += (L * (T_rec_true * p)).z() / table_pts.size();
  EXPECT_NEAR(floor_z, 0.0, kHeightTolM);
  EXPECT_NEAR(table_z, 0.75, kHeightTolM + 0.75 * kTiltTolDeg * M_PI / 180.0);
  EXPECT_NEAR((L.linear() * f->plane.normal - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
}

TEST(Floor, WithoutRotationOnlyTheHeightMoves) {
  std::mt19937 rng(7);
  auto pts = room(rng);
  for (auto& p : pts) p.z() += 0.4;
  auto f = estimate_floor(pts, FloorConfig());
  ASSERT_TRUE(f.is_ok());
  const Eigen::Isometry3d L = levelling_transform(*f, false);
  EXPECT_TRUE(L.linear().isIdentity(1e-15));
  EXPECT_NEAR(L.translation().z(), -0.4, kHeightTolM);
}

TEST(Floor, OnlyWallsOrTooFewPointsAreInfeasible) {
  std::mt19937 rng(9);
  std::vector<Eigen::Vector3d> walls;
  add_wall(&walls, 0.0, 0.0, 3.0, 2.0, rng);
  auto f = estimate_floor(walls, FloorConfig());
  ASSERT_FALSE(f.is_ok());
  EXPECT_EQ(f.status().code(), StatusCode::kInfeasible);
  EXPECT_NE(f.status().message().find("no plane within 40 deg"), std::string::npos) << f.status().message();
  auto g = estimate_floor({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, FloorConfig());
  ASSERT_FALSE(g.is_ok());
  EXPECT_NE(g.status().message().find("fewer than min_inliers"), std::string::npos);
  FloorConfig bad;
  bad.inlier_distance_m = -1;
  EXPECT_EQ(estimate_floor(walls, bad).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace opo
