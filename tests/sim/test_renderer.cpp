#include "opo/sim/renderer.h"

#include <gtest/gtest.h>

#include "opo/core/geometry.h"

namespace opo {
namespace {

constexpr double kDepthTolM = 1e-4;

TEST(Renderer, BoxOfKnownSizeAtKnownPose) {
  Renderer r;
  // A 1 x 1 x 1 m box whose near face is the plane x = 2 (camera looks along +x).
  r.add_mesh(TriangleMesh::box({2.0f, -0.5f, 0.0f}, {3.0f, 0.5f, 1.0f}), 7);
  r.commit();
  const PinholeCamera K{262.5, 262.5, 159.5, 119.5, 320, 240};
  Eigen::Matrix3d R;
  R.col(2) = Eigen::Vector3d::UnitX();   // optical axis
  R.col(0) = -Eigen::Vector3d::UnitY();  // image x right
  R.col(1) = -Eigen::Vector3d::UnitZ();  // image y down
  const Eigen::Isometry3d T = make_pose(Eigen::Vector3d(0, 0, 0.5), R);
  const RenderOutput out = r.render(K, T);
  // Centre pixel: axial depth 2 m on the face, label 7.
  const std::size_t c = 120 * 320 + 160;
  EXPECT_NEAR(out.depth_m[c], 2.0, kDepthTolM);
  EXPECT_EQ(out.labels[c], 7);
  // Every hit pixel back-projects onto the box's near face (x = 2, |y|, |z - 0.5| <= 0.5).
  int hits = 0;
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      const float z = out.depth_m[v * 320 + u];
      if (z == 0.0f) continue;
      ++hits;
      const Eigen::Vector3d p = T * K.backproject({u + 0.5, v + 0.5}, z);
      EXPECT_NEAR(p.x(), 2.0, 1e-3);
      EXPECT_LE(std::abs(p.y()), 0.5 + 1e-3);
      EXPECT_LE(std::abs(p.z() - 0.5), 0.5 + 1e-3);
    }
  // The face spans 1 m at 2 m: 131.25 px on each side.
  EXPECT_NEAR(hits, 131.25 * 131.25, 400);
}

TEST(Mesh, BoxAndTransforms) {
  const TriangleMesh m = TriangleMesh::box({-1, -2, 0}, {1, 2, 1});
  const GravityBox b = mesh_box(m, Eigen::Vector3d(3, 4, 0), kPi / 2);
  EXPECT_LT((b.center - Eigen::Vector3d(3, 4, 0.5)).norm(), 1e-9);
  EXPECT_LT((b.extent - Eigen::Vector3d(2, 4, 1)).norm(), 1e-9);
  EXPECT_EQ(load_mesh("/nonexistent.dae").status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace opo

namespace opo {
namespace {

TEST(Mesh, AwsBedHasItsMeasuredSize) {
  // The data README: the AWS bed is 2.04 x 2.00 m with height 1.26 m (Z_UP, centimetres).
  auto m = load_mesh(std::string(OPO_DATASETS_DIR) + "/meshes/aws_Bed_01/aws_Bed_01_visual.DAE");
  ASSERT_TRUE(m.is_ok()) << m.status().message();
  const auto [lo, hi] = m->bounds();
  const Eigen::Vector3f size = hi - lo;
  const float l = std::max(size.x(), size.y()), w = std::min(size.x(), size.y());
  EXPECT_NEAR(l, 2.04, 0.02);
  EXPECT_NEAR(w, 2.00, 0.02);
  EXPECT_NEAR(size.z(), 1.26, 0.02);
  EXPECT_NEAR(lo.z(), 0.0, 0.02);  // stands on the floor
}

// Equally tight boxes: only the own yaw for a box or the (rectangular) bed; for the vase with
// flowers (footprint area 0.01087 m^2 at yaw 0, 0.01085 m^2 near -40 degrees) also another.
TEST(Mesh, EquivalentYawsOfTheTightestBox) {
  constexpr double kYawTolRad = 0.5 * kPi / 180.0;  // the minima are refined far below a degree
  const double yaw = 0.3;
  const TriangleMesh box = TriangleMesh::box({-1, -0.5f, 0}, {1, 0.5f, 1});
  for (double y : mesh_equivalent_yaws(box, yaw)) EXPECT_NEAR(y, yaw, kYawTolRad);
  auto bed = load_mesh(std::string(OPO_DATASETS_DIR) + "/meshes/aws_Bed_01/aws_Bed_01_visual.DAE");
  ASSERT_TRUE(bed.is_ok());
  const std::vector<double> bed_yaws = mesh_equivalent_yaws(*bed, yaw);
  ASSERT_FALSE(bed_yaws.empty());  // its own yaw is a minimum
  for (double y : bed_yaws) EXPECT_NEAR(y, yaw, kYawTolRad);
  auto vase = load_mesh(std::string(OPO_DATASETS_DIR) + "/meshes/aws_Vase_01/aws_Vase_01_visual.DAE");
  ASSERT_TRUE(vase.is_ok());
  const std::vector<double> vase_yaws = mesh_equivalent_yaws(*vase, 0.0);
  bool quarter_off = false;
  for (double y : vase_yaws) {
    EXPECT_LE(std::abs(y), kPi / 4 + 1e-9);
    quarter_off |= std::abs(y + 40.4 * kPi / 180) < 2 * kYawTolRad;
  }
  EXPECT_TRUE(quarter_off) << "expected an equally tight box near -40.4 degrees";
  // With no tolerance for a larger area, only minima at most as large as yaw 0's remain.
  EXPECT_LE(mesh_equivalent_yaws(*vase, 0.0, 0.0).size(), vase_yaws.size());
}

}  // namespace
}  // namespace opo
