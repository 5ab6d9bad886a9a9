#include "opo/eval/object_eval.h"

#include <gtest/gtest.h>

#include "opo/core/geometry.h"

namespace opo {
namespace {

constexpr double kTol = 1e-9;

LabelledBox box(const std::string& id, const std::string& label, double x, double y, double side = 1.0) {
  LabelledBox b{id, label, {}};
  b.box.center = {x, y, 0.5};
  b.box.extent = Eigen::Vector3d::Constant(side);
  return b;
}

TEST(ObjectEval, MatchesBySameLabelAndOverlapAndCountsMisses) {
  const std::vector<LabelledBox> truth = {box("a", "chair", 0, 0), box("b", "chair", 3, 0), box("c", "bed", 6, 0, 2)};
  // "x" overlaps a; "y" is a chair near b but "z" is a table on top of b (wrong label).
  const std::vector<LabelledBox> est = {box("x", "chair", 0.5, 0), box("z", "table", 3, 0), box("y", "chair", 3.2, 0)};
  const MapScore s = evaluate_object_map(truth, est);
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(*s.objects[0].estimate_id, "x");
  EXPECT_NEAR(s.objects[0].iou_3d, 0.5 / 1.5, kTol);
  EXPECT_NEAR(s.objects[0].size_iou, 1.0, kTol);
  EXPECT_NEAR(s.objects[0].trans_err_m, 0.5, kTol);
  EXPECT_EQ(*s.objects[1].estimate_id, "y");
  EXPECT_FALSE(s.objects[2].estimate_id.has_value());  // no bed estimate: missed
  EXPECT_EQ(s.missed, 1);
  EXPECT_NEAR(s.mean_size_iou, 2.0 / 3.0, kTol);          // missed objects count as 0
  EXPECT_NEAR(s.mean_trans_err_m, (0.5 + 0.2) / 2, kTol);  // errors over matched objects
}

TEST(ObjectEval, EachEstimateMatchesOnceAndFarEstimatesDoNot) {
  const std::vector<LabelledBox> truth = {box("a", "chair", 0, 0), box("b", "chair", 0.4, 0)};
  const std::vector<LabelledBox> est = {box("x", "chair", 0.1, 0), box("far", "chair", 5, 5)};
  const MapScore s = evaluate_object_map(truth, est, 1.0);
  EXPECT_EQ(*s.objects[0].estimate_id, "x");  // the larger overlap wins
  EXPECT_FALSE(s.objects[1].estimate_id.has_value());
  EXPECT_EQ(s.missed, 1);
}

// A truth with a second equally tight orientation (the vase): an estimate at that orientation
// has no rotation error; other measures do not change.
TEST(ObjectEval, RotationErrorIsToTheNearestEquivalentTrueYaw) {
  constexpr double kDeg = kPi / 180.0;
  LabelledBox t = box("vase", "vase", 0, 0, 0.1);
  t.box.extent = {0.09, 0.12, 0.3};
  LabelledBox e = t;
  e.id = "e";
  e.box.yaw_rad = -40.0 * kDeg;
  const MapScore plain = evaluate_object_map({t}, {e});
  EXPECT_NEAR(plain.objects[0].rot_err_rad, 40.0 * kDeg, kTol);
  t.equivalent_yaws_rad = {2.0 * kDeg, -41.0 * kDeg};
  const MapScore eq = evaluate_object_map({t}, {e});
  EXPECT_NEAR(eq.objects[0].rot_err_rad, 1.0 * kDeg, kTol);
  EXPECT_NEAR(eq.mean_rot_err_rad, 1.0 * kDeg, kTol);
  EXPECT_NEAR(eq.objects[0].size_iou, plain.objects[0].size_iou, kTol);
  EXPECT_NEAR(eq.objects[0].iou_3d, plain.objects[0].iou_3d, kTol);
  // Modulo a quarter turn: an estimate at +50 degrees is the box at -40 degrees.
  e.box.yaw_rad = 50.0 * kDeg;
  EXPECT_NEAR(evaluate_object_map({t}, {e}).objects[0].rot_err_rad, 1.0 * kDeg, kTol);
}

}  // namespace
}  // namespace opo
