#include "opo/mapping/object_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "opo/datasets/tum.h"

namespace opo {
namespace {

std::vector<Eigen::Vector3f> box_points(const Eigen::Vector3f& c, const Eigen::Vector3f& e, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) pts.push_back(c + Eigen::Vector3f(u(rng), u(rng), u(rng)).cwiseProduct(e));
  return pts;
}

TEST(ObjectMap, GravityBoxFitRecoversYawAndExtent) {
  std::vector<Eigen::Vector3f> pts = box_points({0, 0, 0.5f}, {1.0f, 0.4f, 1.0f}, 20000, 1);
  const float yaw = 0.5f;
  for (auto& p : pts) p.head<2>() = Eigen::Rotation2Df(yaw) * Eigen::Vector2f(p.head<2>());
  const GravityBox b = fit_gravity_box(pts, 0.0);
  EXPECT_NEAR(std::fmod(b.yaw_rad + 2 * M_PI, M_PI / 2), yaw, 0.02);
  const double l = std::max(b.extent.x(), b.extent.y()), w = std::min(b.extent.x(), b.extent.y());
  EXPECT_NEAR(l, 1.0, 0.02);
  EXPECT_NEAR(w, 0.4, 0.02);
  EXPECT_NEAR(b.extent.z(), 1.0, 0.02);
}

// Points on the four sides and the top of a box (what a complete look around an object
// sees), with Gaussian noise.
std::vector<Eigen::Vector3f> box_surface_points(const Eigen::Vector3f& e, float yaw, float noise_m, int n,
                                                unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  std::uniform_int_distribution<int> face(0, 4);
  std::normal_distribution<float> g(0.0f, noise_m);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3f p(u(rng), u(rng), u(rng));
    const int f = face(rng);
    if (f < 2) p.x() = f == 0 ? -0.5f : 0.5f;
    else if (f < 4) p.y() = f == 2 ? -0.5f : 0.5f;
    else p.z() = 0.5f;
    p = p.cwiseProduct(e) + Eigen::Vector3f(g(rng), g(rng), g(rng));
    p.head<2>() = Eigen::Rotation2Df(yaw) * Eigen::Vector2f(p.head<2>());
    pts.push_back(p);
  }
  return pts;
}

TEST(ObjectMap, GravityBoxYawIsResolvedBelowTheSearchGrid) {
  // 17.19 degrees lies between the 1-degree search grid's points; the golden-section refinement
  // resolves it. Measured error: 0.027 deg; the grid alone leaves 0.19 deg (fails).
  constexpr double kYawTolRad = 0.05 * M_PI / 180.0;
  constexpr double kExtentTolM = 0.05;  // the 2 % percentiles trim the tails
  const float yaw = 0.3f;
  const GravityBox b = fit_gravity_box(box_surface_points({1.2f, 0.5f, 0.7f}, yaw, 0.003f, 20000, 3), 0.02);
  EXPECT_NEAR(std::fmod(b.yaw_rad + 2 * M_PI, M_PI / 2), yaw, kYawTolRad);
  EXPECT_GE(b.yaw_rad, 0.0);
  EXPECT_LT(b.yaw_rad, M_PI / 2);
  const double l = std::max(b.extent.x(), b.extent.y()), w = std::min(b.extent.x(), b.extent.y());
  EXPECT_NEAR(l, 1.2, kExtentTolM);
  EXPECT_NEAR(w, 0.5, kExtentTolM);
}

TEST(ObjectMap, GravityBoxAtAGivenYawIsTheSearchsBoxInItsCanonicalForm) {
  // The yaw given as 0.3 rad plus one, two or minus one quarter turns: the same box, reported
  // at its canonical yaw in [0, 90) degrees with the extents swapped for odd turns, and equal
  // to the footprint search's box for the same points.
  constexpr double kSameBoxTol = 1e-6;
  constexpr double kExtentTolM = 0.05;
  const float yaw = 0.3f;
  const std::vector<Eigen::Vector3f> pts = box_surface_points({1.2f, 0.5f, 0.7f}, yaw, 0.003f, 20000, 3);
  const GravityBox searched = fit_gravity_box(pts, 0.02);
  for (int turns : {0, 1, 2, -1}) {
    const GravityBox b = fit_gravity_box_at_yaw(pts, yaw + turns * 0.5 * M_PI, 0.02);
    EXPECT_NEAR(b.yaw_rad, yaw, kSameBoxTol) << turns;
    EXPECT_NEAR(b.extent.x(), 1.2, kExtentTolM) << turns;
    EXPECT_NEAR(b.extent.y(), 0.5, kExtentTolM) << turns;
    EXPECT_NEAR(b.extent.z(), searched.extent.z(), kSameBoxTol) << turns;
    EXPECT_LT((b.center - searched.center).norm(), kExtentTolM) << turns;
  }
  EXPECT_EQ(fit_gravity_box_at_yaw({}, yaw).extent, GravityBox().extent);
}

// Slow reference: sort, accumulate, first value whose cumulative weight reaches q * total.
double sorted_weighted_percentile(std::vector<std::pair<double, float>> v, double q) {
  std::sort(v.begin(), v.end());
  double total = 0.0;
  for (const auto& e : v) total += e.second;
  double cum = 0.0;
  for (const auto& e : v) {
    cum += e.second;
    if (cum >= q * total) return e.first;
  }
  return v.back().first;
}

TEST(ObjectMap, WeightedPercentileMatchesTheSortedReference) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> val(-3.0, 3.0);
  std::uniform_int_distribution<int> weight(1, 300);  // hit counts
  for (int n : {1, 2, 3, 10, 101, 4000}) {
    std::vector<std::pair<double, float>> v(n);
    for (auto& e : v) e = {val(rng), static_cast<float>(weight(rng))};
    for (double q : {0.0, 0.02, 0.3, 0.5, 0.98, 1.0}) {
      std::vector<std::pair<double, float>> w = v;
      EXPECT_EQ(weighted_percentile(&w, q), sorted_weighted_percentile(v, q)) << "n " << n << " q " << q;
    }
  }
  // Equal weights: the plain percentile.
  std::vector<std::pair<double, float>> u;
  for (int i = 0; i < 100; ++i) u.push_back({static_cast<double>(i), 1.0f});
  EXPECT_EQ(weighted_percentile(&u, 0.5), 49.0);
}

TEST(ObjectMap, VoxelHitsCountFramesNotPoints) {
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> hits;
  const double voxel = 0.1;
  add_frame_to_voxels(&pts, &hits, {{0.01f, 0.01f, 0.01f}, {0.02f, 0.02f, 0.02f}, {0.5f, 0, 0}}, voxel);
  add_frame_to_voxels(&pts, &hits, {{0.03f, 0.03f, 0.03f}, {0.95f, 0, 0}}, voxel);
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_EQ(pts[0], Eigen::Vector3f(0.01f, 0.01f, 0.01f));  // the voxel keeps its first point
  EXPECT_EQ(hits, (std::vector<float>{2.0f, 1.0f, 1.0f}));  // two points of one frame: one hit
  std::vector<Eigen::Vector3f> other{{0.05f, 0.05f, 0.05f}, {2.0f, 0, 0}};
  merge_voxels(&pts, &hits, other, {5.0f, 3.0f}, voxel);
  ASSERT_EQ(pts.size(), 4u);
  EXPECT_EQ(hits, (std::vector<float>{7.0f, 1.0f, 1.0f, 3.0f}));
}

TEST(ObjectMap, StrayVoxelsSeenOnceDoNotStretchTheFusedBox) {
  // A 0.3 x 0.2 x 0.4 m object seen in 60 frames (noise 3 mm), plus, in each frame, a few points
  // smeared up to 0.15 m beyond one side (blurred depth along the view): 13 % of the voxels.
  constexpr double kExtentTolM = 0.03;
  const Eigen::Vector3f e(0.3f, 0.2f, 0.4f);
  ObjectMapConfig cfg;
  cfg.min_cluster_points = 10;
  ObjectMap map(cfg);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int f = 0; f < 60; ++f) {
    std::vector<Eigen::Vector3f> pts = box_surface_points(e, 0.0f, 0.003f, 3000, 100 + f);
    for (auto& p : pts) p.z() += 0.5f;
    for (int k = 0; k < 6; ++k)
      pts.push_back({0.15f + 0.15f * u(rng), -0.1f + 0.2f * u(rng), 0.3f + 0.4f * u(rng)});
    map.integrate({pts, {}, "vase"});
  }
  ASSERT_EQ(map.objects().size(), 1u);
  const MapObject& o = map.objects()[0];
  int once = 0;
  for (float h : o.point_hits) once += h == 1.0f;
  ASSERT_GT(once, 0.1 * o.point_hits.size());  // the strays are a large share of the voxels
  const GravityBox unweighted = fit_gravity_box(o.points, cfg.box_percentile);
  const double l = std::max(o.box.extent.x(), o.box.extent.y()), w = std::min(o.box.extent.x(), o.box.extent.y());
  EXPECT_NEAR(l, 0.3, kExtentTolM);
  EXPECT_NEAR(w, 0.2, kExtentTolM);
  EXPECT_NEAR(o.box.center.x(), 0.0, kExtentTolM);
  EXPECT_GT(std::max(unweighted.extent.x(), unweighted.extent.y()), 0.3 + 2 * kExtentTolM);  // what it fixes
}

TEST(ObjectMap, OverlappingObjectsMergeAndRarelySeenArePruned) {
  ObjectMapConfig cfg;
  cfg.association_distance_m = -10.0;  // never associate: every cluster starts an object
  cfg.min_observations = 1;
  ObjectMap map(cfg);
  map.integrate({box_points({0, 0, 0.5f}, {1, 1, 1}, 2000, 1), {}, "chair"});
  map.integrate({box_points({0.2f, 0, 0.5f}, {1, 1, 1}, 2000, 2), {}, "chair"});   // overlaps the first
  map.integrate({box_points({3, 0, 0.5f}, {1, 1, 1}, 2000, 3), {}, "chair"});      // elsewhere
  map.integrate({box_points({0.1f, 0, 0.5f}, {1, 1, 1}, 2000, 4), {}, "table"});   // other label
  EXPECT_EQ(map.objects().size(), 3u);  // the two overlapping chairs merge as soon as they overlap
  map.finalize();
  EXPECT_EQ(map.objects().size(), 3u);
  // Clusters: the table and the chair at the origin overlap, the far chair is alone.
  EXPECT_EQ(map.clusters().size(), 2u);
  ObjectMapConfig prune;
  prune.min_observations = 2;
  ObjectMap m2(prune);
  m2.integrate({box_points({0, 0, 0.5f}, {1, 1, 1}, 2000, 5), {}, "x"});
  m2.finalize();
  EXPECT_TRUE(m2.objects().empty());
}

TEST(ObjectMap, InstanceMasksGuideTheClusters) {
  auto ds = open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet");
  ASSERT_TRUE(ds.is_ok());
  RgbdFrame f = load_tum_frame(*ds, 0).value();
  f.detections.clear();
  f.instance_mask.assign(640 * 480, 0);
  int expected = 0;
  for (int v = 100; v < 300; ++v)
    for (int u = 200; u < 400; ++u) {
      f.instance_mask[v * 640 + u] = 7;
      const float z = f.depth.depth_m[v * 640 + u];
      expected += z >= 0.3f && z <= 8.0f;
    }
  const auto objs = extract_frame_objects(f, ds->intrinsics, *f.T_world_camera, ObjectMapConfig());
  ASSERT_EQ(objs.size(), 1u);
  EXPECT_EQ(objs[0].label, "instance_7");
  EXPECT_EQ(static_cast<int>(objs[0].pixels.size()), expected);
}

}  // namespace
}  // namespace opo
