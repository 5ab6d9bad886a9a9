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

}  // namespace
}  // namespace opo
