#include "opo/core/camera.h"

#include <gtest/gtest.h>

#include <cmath>

#include "opo/core/geometry.h"

namespace opo {
namespace {

TEST(Camera, ProjectBackprojectRoundTrip) {
  const PinholeCamera cam;
  for (double u : {0.0, 100.5, 320.5, 639.0}) {
    for (double v : {0.0, 240.5, 479.0}) {
      for (double z : {0.5, 2.0, 7.5}) {
        const Eigen::Vector3d p = cam.backproject({u, v}, z);
        EXPECT_NEAR(p.z(), z, 1e-12);
        const auto uv = cam.project(p);
        ASSERT_TRUE(uv.has_value());
        EXPECT_NEAR(uv->x(), u, 1e-9);
        EXPECT_NEAR(uv->y(), v, 1e-9);
      }
    }
  }
  EXPECT_FALSE(cam.project({0.0, 0.0, -1.0}).has_value());
  EXPECT_FALSE(cam.project({0.0, 0.0, 0.0}).has_value());
}

TEST(Camera, KinectFovIs60DegreesHorizontally) {
  const PinholeCamera cam;
  EXPECT_NEAR(cam.horizontal_fov_rad(), 60.0 * kPi / 180.0, 1e-3);
}

TEST(Camera, FovBoxMatchesAuthorsMargins) {
  const ImageBox b = fov_box(PinholeCamera{}, 120, 90);
  EXPECT_DOUBLE_EQ(b.x_min, 120);
  EXPECT_DOUBLE_EQ(b.y_min, 90);
  EXPECT_DOUBLE_EQ(b.x_max, 520);
  EXPECT_DOUBLE_EQ(b.y_max, 390);
  EXPECT_THROW(fov_box(PinholeCamera{}, 320, 10), std::invalid_argument);
  EXPECT_THROW(fov_box(PinholeCamera{}, -1, 10), std::invalid_argument);
}

TEST(Camera, ValidateRejectsBadIntrinsics) {
  EXPECT_TRUE(PinholeCamera{}.validate().is_ok());
  EXPECT_FALSE((PinholeCamera{0, 500, 320, 240, 640, 480}.validate().is_ok()));
  EXPECT_FALSE((PinholeCamera{500, 500, 320, 240, 0, 480}.validate().is_ok()));
  EXPECT_FALSE((PinholeCamera{NAN, 500, 320, 240, 640, 480}.validate().is_ok()));
}

}  // namespace
}  // namespace opo
