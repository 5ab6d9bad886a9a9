// Sensor model and the render -> sense -> map chain on a box of known size at a known pose.
#include "opo/sim/sensor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "opo/core/geometry.h"
#include "opo/eval/box_metrics.h"
#include "opo/mapping/object_map.h"
#include "opo/sim/renderer.h"
#include "opo/sim/robot_body.h"
#include "support/test_camera.h"
#include "support/record.h"

namespace opo {
namespace {
using test::kinect;
using test::look_at;

constexpr double kDepthTol = 1e-3;      // noise-free depth vs the analytic plane distance (m)
constexpr double kPixelAreaTol = 0.02;  // mask area vs the projected face area (fraction)
constexpr double kBoxTol = 0.05;        // fitted box vs truth (m): 2.5 SDF voxels (robust percentiles trim edges)

SensorModelConfig noise_free() {
  SensorModelConfig c;
  c.noise_coeff_per_m = 0.0;
  c.dropout_cos = 0.0;
  return c;
}

// Camera views evenly around an object (from phase_rad), distances cycling through radii,
// height_m above its centre, all looking at the centre.
struct ViewRing {
  int count = 8;
  double phase_rad = 0.0;
  std::vector<double> radii = {1.8};
  double height_m = 0.95;
};

// A box standing on the floor at (x, y) with the given extent and yaw; by default 0.6 x 0.4 x
// 0.5 m at (2, 0.5), yawed by 0.3 rad.
struct BoxScene {
  GravityBox truth;
  Renderer renderer;
  explicit BoxScene(const Eigen::Vector2d& xy = {2.0, 0.5}, const Eigen::Vector3d& extent = {0.6, 0.4, 0.5},
                    double yaw_rad = 0.3) {
    truth.center = {xy.x(), xy.y(), 0.5 * extent.z()};
    truth.extent = extent;
    truth.yaw_rad = yaw_rad;
    const Eigen::Vector3f half = (0.5 * extent).cast<float>();
    const TriangleMesh local =
        TriangleMesh::box({-half.x(), -half.y(), 0.0f}, {half.x(), half.y(), 2 * half.z()});
    renderer.add_mesh(local.transformed(make_pose({xy.x(), xy.y(), 0.0}, so3_exp({0, 0, yaw_rad}))), 1);
    renderer.add_mesh(TriangleMesh::box({-10, -10, -0.1f}, {10, 10, 0}), 0);
    renderer.commit();
  }
  // The views sensed and mapped; finalized. By default eight at 1.8 m, camera 1.2 m high.
  void map_views_around(const PinholeCamera& K, const ObjectMapConfig& oc, ObjectMap* map,
                        const ViewRing& views = {}) const {
    for (int k = 0; k < views.count; ++k) {
      const double a = 2 * M_PI * k / views.count + views.phase_rad;
      const double r = views.radii[static_cast<std::size_t>(k) % views.radii.size()];
      const Eigen::Isometry3d T =
          look_at(truth.center + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), views.height_m), truth.center);
      RgbdFrame f = apply_sensor_model(renderer.render(K, T), K, CameraTwist{}, SensorModelConfig{}, k, 0.1 * k);
      for (const FrameObject& fo : extract_frame_objects(f, K, T, oc)) map->integrate(fo, &f, &K, &T);
    }
    map->finalize();
  }
};

TEST(Sensor, NoiseFreeDepthAndMaskOfAKnownBox) {
  BoxScene s;
  const PinholeCamera K = kinect();
  // Face-on: the camera 1.5 m in front of the box's -x face (its normal is the box's -x axis).
  const Eigen::Vector3d n = so3_exp({0, 0, 0.3}) * Eigen::Vector3d(-1, 0, 0);
  const Eigen::Vector3d face_centre = s.truth.center + 0.3 * n;
  const Eigen::Isometry3d T = look_at(face_centre + 1.5 * n, face_centre);
  const RenderOutput r = s.renderer.render(K, T);
  const RgbdFrame f = apply_sensor_model(r, K, CameraTwist{}, noise_free(), 0, 0.0);
  const int c = 240 * 640 + 320;
  EXPECT_NEAR(f.depth.depth_m[c], 1.5, kDepthTol);
  EXPECT_EQ(f.instance_mask[c], 1);
  // Mask area: the face (0.4 x 0.5 m at 1.5 m) projects to (525 * 0.4 / 1.5) x (525 * 0.5 / 1.5) px.
  int area = 0;
  for (auto m : f.instance_mask) area += m == 1;
  const double expected = (525 * 0.4 / 1.5) * (525 * 0.5 / 1.5);
  EXPECT_NEAR(area / expected, 1.0, kPixelAreaTol);
  // Colour is shaded, not black, where the box is.
  EXPECT_GT(int(f.color.rgb[3 * c]) + f.color.rgb[3 * c + 1] + f.color.rgb[3 * c + 2], 60);
}

TEST(Sensor, NoiseGrowsWithDepthSquaredAndIsSeeded) {
  BoxScene s;
  const PinholeCamera K = kinect();
  SensorModelConfig cfg;
  cfg.dropout_cos = 0.0;
  const Eigen::Isometry3d T = look_at({-1.0, 0.5, 3.0}, {2.0, 0.5, 0.0});  // floor at 3-6 m
  const RenderOutput r = s.renderer.render(K, T);
  const RgbdFrame a = apply_sensor_model(r, K, CameraTwist{}, cfg, 3, 0.0);
  const RgbdFrame b = apply_sensor_model(r, K, CameraTwist{}, cfg, 3, 0.0);
  EXPECT_EQ(a.depth.depth_m, b.depth.depth_m);  // deterministic
  double sq = 0;
  int n = 0;
  for (std::size_t i = 0; i < r.depth_m.size(); ++i)
    if (r.labels[i] == 0 && a.depth.depth_m[i] > 0) {
      const double e = a.depth.depth_m[i] - r.depth_m[i];
      sq += e * e / std::pow(r.depth_m[i], 4);
      ++n;
    }
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(std::sqrt(sq / n), cfg.noise_coeff_per_m, 0.1 * cfg.noise_coeff_per_m);  // sigma / z^2
}

TEST(Sensor, MotionBlurInvalidatesFastMovingPixels) {
  BoxScene s;
  const PinholeCamera K = kinect();
  const Eigen::Isometry3d T = look_at({0.0, 0.5, 1.2}, {2.0, 0.5, 0.25});
  const RenderOutput r = s.renderer.render(K, T);
  CameraTwist slow, fast;
  slow.angular_radps = {0, 0.1, 0};  // 525 * 0.1 * 0.015 = 0.8 px: sharp
  fast.angular_radps = {0, 1.0, 0};  // 7.9 px: blurred out
  SensorStats ss, sf;
  apply_sensor_model(r, K, slow, noise_free(), 0, 0.0, &ss);
  apply_sensor_model(r, K, fast, noise_free(), 0, 0.0, &sf);
  EXPECT_EQ(ss.blurred_invalid, 0);
  EXPECT_GT(sf.blurred_invalid, ss.valid / 2);
  EXPECT_NEAR(pixel_motion_px(K, {0, 0, 2}, fast, 0.015), 525 * 1.0 * 0.015, 1e-9);
}

TEST(Sensor, TruncatedInstancesAreReportedAndTheRobotIsNeverMasked) {
  BoxScene s;
  const PinholeCamera K = kinect();
  // Looking 0.8 m to the side of the box from 1.5 m: the box is cut by the image border, so it
  // is reported truncated (mapping does not model from it); mask and depth stay.
  const Eigen::Vector3d n = so3_exp({0, 0, 0.3}) * Eigen::Vector3d(-1, 0, 0);
  const Eigen::Vector3d side = so3_exp({0, 0, 0.3}) * Eigen::Vector3d(0, 1, 0);
  const Eigen::Vector3d face_centre = s.truth.center + 0.3 * n;
  const Eigen::Isometry3d T = look_at(face_centre + 1.5 * n, face_centre + 0.8 * side);
  const RenderOutput r = s.renderer.render(K, T);
  SensorStats st;
  const RgbdFrame f = apply_sensor_model(r, K, CameraTwist{}, noise_free(), 0, 0.0, &st);
  EXPECT_EQ(st.truncated_instances, 1);
  ASSERT_EQ(f.truncated_ids.size(), 1u);
  EXPECT_EQ(f.truncated_ids[0], 1);
  int masked = 0;
  for (auto m : f.instance_mask) masked += m == 1;
  EXPECT_GT(masked, 1000);
  int box_depth = 0;
  for (std::size_t i = 0; i < r.labels.size(); ++i) box_depth += r.labels[i] == 1 && f.depth.depth_m[i] > 0;
  EXPECT_GT(box_depth, 1000);
  // Robot pixels have depth but never a mask.
  RenderOutput robot = r;
  std::fill(robot.labels.begin(), robot.labels.end(), kRobotLabel);
  const RgbdFrame g = apply_sensor_model(robot, K, CameraTwist{}, noise_free(), 0, 0.0, &st);
  EXPECT_TRUE(g.truncated_ids.empty());
  EXPECT_GT(st.robot_pixels, 0);
  for (auto m : g.instance_mask) ASSERT_EQ(m, 0);
}

TEST(Sensor, SelfFilterRemovesTheRobotsPixelsAndAPaddingAroundThem) {
  // A rendered frame whose left half is labelled as the robot's body: the self-filter clears the
  // depth and mask there and `pad` columns beyond, and nothing else.
  BoxScene s;
  const PinholeCamera K = kinect();
  RenderOutput r = s.renderer.render(K, look_at(s.truth.center + Eigen::Vector3d(-2.0, 0.0, 0.6), s.truth.center));
  constexpr int kHalf = 320, kPad = 2;
  for (int v = 0; v < r.height; ++v)
    for (int u = 0; u < kHalf; ++u) r.labels[static_cast<std::size_t>(v) * r.width + u] = kRobotLabel;
  RgbdFrame f = apply_sensor_model(r, K, CameraTwist{}, noise_free(), 0, 0.0);
  const RgbdFrame before = f;
  const int cleared = remove_robot_pixels(r, kPad, &f);
  int expected = 0;
  for (int v = 0; v < r.height; ++v)
    for (int u = 0; u < r.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * r.width + u;
      if (u < kHalf + kPad) {
        expected += before.depth.depth_m[i] > 0;
        ASSERT_EQ(f.depth.depth_m[i], 0.0f) << u << "," << v;
        ASSERT_EQ(f.instance_mask[i], 0);
      } else {
        ASSERT_EQ(f.depth.depth_m[i], before.depth.depth_m[i]) << u << "," << v;
        ASSERT_EQ(f.instance_mask[i], before.instance_mask[i]);
      }
    }
  EXPECT_GT(expected, 10000);
  EXPECT_EQ(cleared, expected);
}

TEST(Sensor, MappedBoxMatchesTheTruth) {
  BoxScene s;
  const PinholeCamera K = kinect();
  ObjectMapConfig oc;
  oc.sdf_voxel_m = 0.02;
  ObjectMap map(oc);
  s.map_views_around(K, oc, &map);
  for (const auto& o : map.objects())
    test::record("object_" + o.label, "object %s: centre %.3f %.3f %.3f extent %.3f %.3f %.3f yaw %.3f, %d observations\n", o.label.c_str(),
                o.box.center.x(), o.box.center.y(), o.box.center.z(), o.box.extent.x(), o.box.extent.y(),
                o.box.extent.z(), o.box.yaw_rad, o.n_observations);
  ASSERT_EQ(map.objects().size(), 1u);
  const GravityBox& b = map.objects()[0].box;
  EXPECT_LT(translation_error_m(b, s.truth), kBoxTol);
  const GravityBox e = equivalent_box_nearest(b, s.truth);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.extent[i], s.truth.extent[i], kBoxTol) << i;
  EXPECT_LT(rotation_error_rad(b, s.truth), 0.05);
  EXPECT_GT(iou_3d(b, s.truth), 0.8);
}

TEST(Sensor, TheObjectsVoxelsFollowItsSize) {
  // The simulator's mapping (4 cm voxels at most, 30 across an object, 2 cm at least): the
  // 0.6 m box gets 2 cm voxels; with sdf_voxels_across 0 it keeps the 4 cm.
  BoxScene s;
  const PinholeCamera K = kinect();
  for (const double across : {30.0, 0.0}) {
    ObjectMapConfig oc;
    oc.sdf_voxel_m = 0.04;
    oc.sdf_truncation_m = 0.1;
    oc.sdf_voxels_across = across;
    oc.sdf_min_voxel_m = 0.02;
    ObjectMap map(oc);
    s.map_views_around(K, oc, &map);
    ASSERT_EQ(map.objects().size(), 1u);
    const MapObject& o = map.objects()[0];
    ASSERT_TRUE(o.sdf);
    // The first view's box is the longest horizontal extent seen then: 0.6 m or a little less.
    EXPECT_NEAR(o.sdf->voxel_m(), across > 0 ? 0.02 : 0.04, 1e-9) << across;
    EXPECT_LT(translation_error_m(o.box, s.truth), kBoxTol);
    EXPECT_LT(rotation_error_rad(o.box, s.truth), 0.05);
  }
}

TEST(Sensor, TheFittedYawFollowsASmallYawOffTheGridsAxes) {
  // The SDF's voxel grid is aligned with the world's axes, and so are most objects of a room:
  // a desk-sized box turned by a fraction of a degree must come out turned, not snapped onto
  // the grid's axis (which would flatter every method whose pose error is small). 24 true-pose
  // views at 1.5-2.9 m, the simulator's 4 cm voxels. Measured: 0.024 deg off at 0.3 deg, 0.049
  // deg off at 1.5 deg (and 0.01-0.35 deg from 0.1 to 5 deg; 0.01-0.2 deg with 2 cm voxels).
  constexpr double kYawTolDeg = 0.1;
  const PinholeCamera K = kinect();
  for (const double deg : {0.3, 1.5}) {
    const BoxScene s({2.0, 0.5}, {1.2, 0.6, 0.75}, deg * M_PI / 180);
    ObjectMapConfig oc;
    oc.sdf_voxel_m = 0.04;
    oc.sdf_truncation_m = 0.1;
    oc.sdf_voxels_across = 0;
    ObjectMap map(oc);
    s.map_views_around(K, oc, &map, {24, 0.37, {1.5, 2.2, 2.9}, 0.9});
    ASSERT_EQ(map.objects().size(), 1u) << deg;
    EXPECT_LT(rotation_error_rad(map.objects()[0].box, s.truth) * 180 / M_PI, kYawTolDeg) << deg;
  }
}

}  // namespace
}  // namespace opo
