#include "opo/perception/segmentation.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include "support/record.h"

namespace opo {
namespace {

// The target over the five mOSD clouds together; the plain Euclidean-clustering reference is
// recorded beside it.
constexpr double kMinMeanIou = 0.85;

TEST(Segmentation, MosdBestMatchIou) {
  double sum = 0.0, sum_euclid = 0.0;
  int segments = 0;
  for (const char* name : {"test1", "test12", "test33", "test44", "test56"}) {
    std::vector<std::uint32_t> truth;
    auto cloud = load_pcd(std::string(OPO_DATASETS_DIR) + "/mosd/" + name + ".pcd", &truth);
    ASSERT_TRUE(cloud.is_ok()) << cloud.status().message();
    ASSERT_EQ(truth.size(), cloud->size());
    const SegmentationResult r = segment_cloud(*cloud, SegmentationConfig());
    const double iou = mean_best_match_iou(truth, r.labels);
    // Reference in the same run: the same plane removal, then plain Euclidean clustering
    // (1 cm, no normal, convexity or colour test).
    SegmentationConfig euclid;
    euclid.max_edge_base_m = 0.01;
    euclid.max_edge_depth_slope = 0.0;
    euclid.smooth_angle_deg = 180.0;
    euclid.concavity_tolerance = 10.0;
    euclid.use_color = false;
    euclid.patch_smooth_angle_deg = 180.0;
    euclid.patch_concavity_tolerance = -10.0;
    const double iou_euclid = mean_best_match_iou(truth, segment_cloud(*cloud, euclid).labels);
    std::size_t n_gt = 0;
    {
      std::vector<std::uint32_t> ids;
      for (auto t : truth)
        if (t >= 20 && std::find(ids.begin(), ids.end(), t) == ids.end()) ids.push_back(t);
      n_gt = ids.size();
    }
    test::record(name, "%-7s segments %2d (truth %zu), plane %s, mean best-match IoU %.3f (Euclidean "
                "reference %.3f)\n", name, r.num_segments, n_gt, r.plane_found ? "yes" : "no", iou, iou_euclid);
    sum += iou * n_gt;
    sum_euclid += iou_euclid * n_gt;
    segments += static_cast<int>(n_gt);
  }
  const double mean = sum / segments;
  test::record("summary", "all five: mean best-match IoU over %d truth segments %.3f (Euclidean reference %.3f)\n",
              segments, mean, sum_euclid / segments);
  EXPECT_GE(mean, kMinMeanIou);
}

TEST(Segmentation, TwoTouchingBoxesOnAPlaneSeparate) {
  // Synthetic organised scene: a table plane and two boxes side by side, touching, the second
  // set back by 5 cm.
  PointCloud c;
  c.width = 320;
  c.height = 240;
  c.points.assign(c.width * c.height, Eigen::Vector3f::Constant(NAN));
  auto box_hit = [](const Eigen::Vector3f& o, const Eigen::Vector3f& d, const Eigen::Vector3f& lo,
                    const Eigen::Vector3f& hi, float* t) {
    float t0 = 0, t1 = 1e9;
    for (int k = 0; k < 3; ++k) {
      const float a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
      t0 = std::max(t0, std::min(a, b));
      t1 = std::min(t1, std::max(a, b));
    }
    *t = t0;
    return t0 < t1;
  };
  // Camera at the origin looking along +z, tilted so the table (y = 0.3) is visible.
  const Eigen::Vector3f boxes[2][2] = {{{-0.25f, 0.1f, 1.0f}, {0.0f, 0.3f, 1.3f}},
                                       {{0.0f, 0.05f, 1.05f}, {0.2f, 0.3f, 1.3f}}};  // set back 5 cm
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const Eigen::Vector3f d((u - 160) / 262.5f, (v - 120) / 262.5f, 1.0f);
      float best = 1e9;
      for (const auto& b : boxes) {
        float t;
        if (box_hit(Eigen::Vector3f::Zero(), d, b[0], b[1], &t)) best = std::min(best, t);
      }
      if (d.y() > 0) best = std::min(best, 0.3f / d.y());  // table plane y = 0.3
      if (best < 3.0f) c.points[v * c.width + u] = best * d;
    }
  SegmentationConfig cfg;
  cfg.min_plane_points = 2000;
  const SegmentationResult r = segment_cloud(c, cfg);
  EXPECT_TRUE(r.plane_found);
  EXPECT_EQ(r.num_segments, 2);
}

}  // namespace
}  // namespace opo
