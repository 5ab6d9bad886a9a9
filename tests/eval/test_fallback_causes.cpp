// Tracking fallbacks classified by cause from the tracker's failed test and the frame's sensor
// counts (eval/sim_metrics.h): each rule on a frame built for it.
#include <gtest/gtest.h>

#include "opo/eval/sim_metrics.h"

namespace opo {
namespace {

SimFrameRecord fallback(const std::string& kind, int valid, int out_of_range, int grazing, int blurred_invalid,
                        int blurred_noisy = 0, int robot = 0) {
  SimFrameRecord f;
  f.tracking_fallback = true;
  f.tracking_status = "fallback";
  f.tracking_failure_kind = kind;
  f.sensor.valid = valid;
  f.sensor.out_of_range = out_of_range;
  f.sensor.grazing = grazing;
  f.sensor.blurred_invalid = blurred_invalid;
  f.sensor.blurred_noisy = blurred_noisy;
  f.sensor.robot_pixels = robot;
  return f;
}

std::string cause(const SimFrameRecord& f, bool after_loss = false) { return fallback_cause_name(classify_fallback(f, after_loss)); }

TEST(FallbackCauses, TooFewPointsByWhereThePixelsWent) {
  EXPECT_EQ(cause(fallback("too_few_points", 100, 250000, 1000, 500)), "out_of_range");  // against furniture
  EXPECT_EQ(cause(fallback("too_few_points", 100, 1000, 2000, 250000)), "blur");
  EXPECT_EQ(cause(fallback("too_few_points", 100, 10, 250000, 500)), "few_points");       // grazing walls
  EXPECT_EQ(cause(fallback("too_few_points", 0, 0, 0, 0)), "few_points");                  // nothing in view
}

TEST(FallbackCauses, LowOverlapIsBlurOnlyWhenMostPointsAreBlurred) {
  EXPECT_EQ(cause(fallback("low_inlier_fraction", 300000, 0, 0, 0)), "low_overlap");
  EXPECT_EQ(cause(fallback("low_inlier_fraction", 300000, 0, 0, 0), true), "low_overlap_after_loss");
  EXPECT_EQ(cause(fallback("low_inlier_fraction", 200000, 0, 0, 10000, 150000)), "blur");
  EXPECT_EQ(cause(fallback("low_inlier_fraction", 200000, 0, 0, 0, 50000)), "low_overlap");
}

TEST(FallbackCauses, TheOtherTestsAndTheRobot) {
  EXPECT_EQ(cause(fallback("contradicts_map", 300000, 0, 0, 0)), "contradicts_map");
  EXPECT_EQ(cause(fallback("jump", 300000, 0, 0, 0)), "prediction_jump");
  EXPECT_EQ(cause(fallback("degenerate", 300000, 0, 0, 0)), "degenerate");
  EXPECT_EQ(cause(fallback("none", 300000, 0, 0, 0)), "other");
  // The robot's own pixels at least half the valid ones: whatever test failed.
  EXPECT_EQ(cause(fallback("low_inlier_fraction", 100000, 0, 0, 0, 0, 60000)), "robot_in_view");
  EXPECT_EQ(cause(fallback("low_inlier_fraction", 100000, 0, 0, 0, 0, 40000)), "low_overlap");
}

TEST(FallbackCauses, RunMetricsCountEveryFallbackOnce) {
  SimRun run;
  run.objects = std::make_shared<ObjectMap>();
  run.frames = {fallback("too_few_points", 0, 300000, 0, 0), fallback("low_inlier_fraction", 300000, 0, 0, 0),
                SimFrameRecord(), fallback("low_inlier_fraction", 300000, 0, 0, 0)};
  run.frames[2].tracking_status = "tracked";
  run.tracking_fallbacks = 3;
  Scene scene;
  const SimMetrics m = compute_sim_metrics(scene, run);
  int total = 0;
  for (int n : m.fallback_causes) total += n;
  EXPECT_EQ(total, m.tracking_fallbacks);
  EXPECT_EQ(m.fallback_causes[int(FallbackCause::kOutOfRange)], 1);
  EXPECT_EQ(m.fallback_causes[int(FallbackCause::kLowOverlapAfterLoss)], 1);  // after the out-of-range frame
  EXPECT_EQ(m.fallback_causes[int(FallbackCause::kLowOverlap)], 1);           // after a tracked frame
  const std::string csv = sim_frames_csv(run);
  EXPECT_NE(csv.find(",out_of_range,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("fallback_cause,failure\n"), std::string::npos);
}

}  // namespace
}  // namespace opo
