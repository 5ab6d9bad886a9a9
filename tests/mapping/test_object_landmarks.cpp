// The object-landmark window: consistent box observations of known objects pull a drifted pose
// chain back; observations that disagree with the tracked motion are outweighed; truncated boxes
// and boxes overlapping no object are ignored.
#include "opo/mapping/object_landmarks.h"

#include <gtest/gtest.h>

#include "opo/core/geometry.h"
#include "support/test_camera.h"

namespace opo {
namespace {
using test::kinect;
using test::look_at;

constexpr double kCorrectedShare = 0.6;  // lateral error left after 8 frames (10 px box sigma, 3 cm anchor)

std::map<int, Ellipsoid> three_objects() {
  std::map<int, Ellipsoid> m;
  const Eigen::Vector3d c[3] = {{3.0, -0.6, 0.4}, {3.4, 0.5, 0.3}, {2.6, 0.1, 0.6}};
  for (int k = 0; k < 3; ++k) {
    Ellipsoid e;
    e.center = c[k];
    e.radii = {0.25, 0.2, 0.3};
    m[k + 1] = e;
  }
  return m;
}

TEST(LandmarkWindow, BoxesOfKnownObjectsPullADriftedChainBack) {
  const auto objects = three_objects();
  const PinholeCamera K = kinect();
  LandmarkWindowConfig cfg;
  cfg.corrections_fed_back = false;  // the drifted chain below is given, not re-tracked
  cfg.max_step_m = 0.1;              // one solve removes a 6 cm drift
  cfg.max_step_rad = 0.05;
  LandmarkWindow w(cfg);
  // The true camera walks sideways; the tracked chain has the right motion but sits 6 cm to the
  // side (drift). Boxes are the true projections.
  const Eigen::Isometry3d drift = make_pose({0, 0.06, 0}, Eigen::Matrix3d::Identity());
  Eigen::Isometry3d last;
  Eigen::Isometry3d truth;
  for (int i = 0; i < 8; ++i) {
    truth = look_at({0.0, -0.3 + 0.08 * i, 1.0}, {3.0, -0.3 + 0.08 * i, 0.4});
    std::vector<ObservedBox> boxes;
    for (const auto& [id, e] : objects) {
      const ProjectedBox p = project_ellipsoid(e, K, truth);
      ASSERT_TRUE(p.ok());
      boxes.push_back({p.box, -1});  // associated by overlap
    }
    int used = 0;
    last = w.add_and_optimise(drift * truth, boxes, objects, K, &used);
    EXPECT_GT(used, 0);
  }
  const double before = (drift * truth).translation().y() - truth.translation().y();
  const double after = std::abs(last.translation().y() - truth.translation().y());
  EXPECT_NEAR(before, 0.06, 1e-12);
  EXPECT_LT(after, kCorrectedShare * before);
}

TEST(LandmarkWindow, TruncatedAndUnmatchedBoxesAreIgnored) {
  const auto objects = three_objects();
  const PinholeCamera K = kinect();
  LandmarkWindow w;
  const Eigen::Isometry3d T = look_at({0.0, 0.0, 1.0}, {3.0, 0.0, 0.4});
  std::vector<ObservedBox> boxes = {{ImageBox{0, 100, 80, 200}, -1},       // touches the border
                                    {ImageBox{300, 10, 320, 30}, -1}};     // overlaps no object
  int used = -1;
  const Eigen::Isometry3d out = w.add_and_optimise(T, boxes, objects, K, &used);
  EXPECT_EQ(used, 0);
  EXPECT_TRUE(out.isApprox(T));
}

TEST(LandmarkWindow, APlanarWindowMovesOnlyYawAndPositionOnTheFloor) {
  const auto objects = three_objects();
  const PinholeCamera K = kinect();
  LandmarkWindowConfig cfg;
  cfg.planar = true;
  cfg.corrections_fed_back = false;
  cfg.max_step_m = 0.1;
  cfg.max_step_rad = 0.05;
  LandmarkWindow w(cfg);
  // Drift sideways and in yaw; the tracked chain's height, roll and pitch are the truth's, and a
  // planar window must leave them exactly as tracked.
  const Eigen::Isometry3d drift = make_pose({0, 0.06, 0}, so3_exp(Eigen::Vector3d(0, 0, 0.01)));
  Eigen::Isometry3d last, truth, tracked;
  for (int i = 0; i < 8; ++i) {
    truth = look_at({0.0, -0.3 + 0.08 * i, 1.0}, {3.0, -0.3 + 0.08 * i, 0.4});
    tracked = drift * truth;
    std::vector<ObservedBox> boxes;
    for (const auto& [id, e] : objects) boxes.push_back({project_ellipsoid(e, K, truth).box, -1});
    last = w.add_and_optimise(tracked, boxes, objects, K);
  }
  constexpr double kExact = 1e-9;
  EXPECT_NEAR(last.translation().z(), tracked.translation().z(), kExact);
  const Eigen::Vector3d z_cam_tracked = tracked.linear().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d z_cam_out = last.linear().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT((z_cam_out - z_cam_tracked).norm(), kExact);  // the world's vertical seen by the camera
  const double before = (tracked.translation() - truth.translation()).head<2>().norm();
  const double after = (last.translation() - truth.translation()).head<2>().norm();
  EXPECT_LT(after, kCorrectedShare * before);
}

TEST(LandmarkWindow, CorrectionsFedBackToTheTrackerAreNotAppliedTwice) {
  const auto objects = three_objects();
  const PinholeCamera K = kinect();
  LandmarkWindow w;  // corrections_fed_back: the tracker continues from each returned pose
  // The tracker's motion drifts 1 mm sideways per frame; without the landmarks 100 frames end 10 cm off.
  const Eigen::Isometry3d step_drift = make_pose({0, 0.001, 0}, Eigen::Matrix3d::Identity());
  auto truth_at = [](int i) { return look_at({0.0, -0.3 + 0.006 * i, 1.0}, {3.0, -0.3 + 0.006 * i, 0.4}); };
  Eigen::Isometry3d returned = truth_at(0);
  double worst = 0.0;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Isometry3d truth = truth_at(i);
    const Eigen::Isometry3d tracked = i == 0 ? truth : step_drift * returned * (truth_at(i - 1).inverse() * truth);
    std::vector<ObservedBox> boxes;
    for (const auto& [id, e] : objects) boxes.push_back({project_ellipsoid(e, K, truth).box, -1});
    returned = w.add_and_optimise(tracked, boxes, objects, K);
    worst = std::max(worst, (returned.translation() - truth.translation()).norm());
  }
  constexpr double kBoundedError = 0.02;  // m (measured 0.013): the landmarks hold the drift, it never compounds
  EXPECT_LT(worst, kBoundedError);
}

TEST(LandmarkWindow, ANearObjectFillingMuchOfTheImageIsNoLandmark) {
  // Its silhouette's centre and its ellipsoid's projected centre part under perspective.
  const PinholeCamera K = kinect();
  std::map<int, Ellipsoid> near;
  near[1].center = {1.2, 0.0, 1.0};
  near[1].radii = {0.3, 0.3, 0.3};
  const Eigen::Isometry3d T = look_at({0.0, 0.0, 1.0}, {3.0, 0.0, 1.0});
  const ProjectedBox p = project_ellipsoid(near[1], K, T);
  ASSERT_TRUE(p.ok());
  ASSERT_GT(p.box.height(), 0.35 * K.height);  // inside the image, more than 35 % of its height
  LandmarkWindow w;
  int used = -1;
  w.add_and_optimise(T, {{p.box, -1}}, near, K, &used);
  EXPECT_EQ(used, 0);
  LandmarkWindowConfig all;
  all.max_box_fraction = 1.0;
  LandmarkWindow w_all(all);
  w_all.add_and_optimise(T, {{p.box, -1}}, near, K, &used);
  EXPECT_EQ(used, 1);
}

TEST(LandmarkWindow, AnObjectDroppedFromTheMapLeavesTheWindowsOlderBoxesUnused) {
  auto objects = three_objects();
  const PinholeCamera K = kinect();
  LandmarkWindow w;
  const Eigen::Isometry3d T = look_at({0.0, 0.0, 1.0}, {3.0, 0.0, 0.4});
  std::vector<ObservedBox> boxes;
  for (const auto& [id, e] : objects) boxes.push_back({project_ellipsoid(e, K, T).box, -1});
  int used = 0;
  w.add_and_optimise(T, boxes, objects, K, &used);
  EXPECT_EQ(used, 3);
  objects.erase(1);  // merged into another object, or no longer trusted
  w.add_and_optimise(T, {}, objects, K, &used);
  EXPECT_EQ(used, 2);  // the first frame's boxes of objects 2 and 3
}

// A synthetic 64 x 48 frame with rectangles of instance ids at given depths.
RgbdFrame mask_frame() {
  RgbdFrame f;
  f.depth.width = 64;
  f.depth.height = 48;
  f.depth.depth_m.assign(64 * 48, 4.0f);  // a wall behind everything (no instance)
  f.instance_mask.assign(64 * 48, 0);
  auto rect = [&f](int id, int x0, int y0, int x1, int y1, float d) {
    for (int v = y0; v < y1; ++v)
      for (int u = x0; u < x1; ++u) {
        f.instance_mask[v * 64 + u] = static_cast<std::uint16_t>(id);
        f.depth.depth_m[v * 64 + u] = d;
      }
  };
  rect(1, 5, 5, 20, 20, 2.0f);   // partly hidden by 2
  rect(2, 15, 10, 30, 25, 1.0f);  // in front of 1
  rect(3, 40, 30, 64, 48, 2.0f);  // cut by the border (listed as truncated)
  rect(4, 35, 5, 45, 15, 1.5f);   // in front of 5, which it touches
  rect(5, 45, 5, 55, 15, 3.0f);
  f.truncated_ids = {3};
  return f;
}

TEST(LandmarkBoxes, OccludedAndTruncatedMasksAreSkipped) {
  std::vector<int> ids;
  const std::vector<ObservedBox> boxes = unoccluded_mask_boxes(mask_frame(), 0.05, &ids);
  ASSERT_EQ(ids, (std::vector<int>{2, 4}));
  EXPECT_EQ(boxes[0].box.x_min, 15);  // exclusive upper bounds: the pixel grid's box
  EXPECT_EQ(boxes[0].box.y_min, 10);
  EXPECT_EQ(boxes[0].box.x_max, 30);
  EXPECT_EQ(boxes[0].box.y_max, 25);
  EXPECT_EQ(boxes[1].box.x_min, 35);
  EXPECT_EQ(boxes[1].box.x_max, 45);
  EXPECT_EQ(boxes[0].object_id, -1);
}

TEST(LandmarkBoxes, AnUnmeasuredNeighbourCountsAsAPossibleOccluder) {
  RgbdFrame f = mask_frame();
  f.depth.depth_m[5 * 64 + 44] = 0.0f;  // instance 4's pixel next to 5: no depth
  std::vector<int> ids;
  unoccluded_mask_boxes(f, 0.05, &ids);
  EXPECT_EQ(ids, (std::vector<int>{2}));
}

}  // namespace
}  // namespace opo
