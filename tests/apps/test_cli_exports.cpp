// The map exports of opo map (and opo run, which writes the same set) on the real TUM cabinet,
// read back with PCL and with an independent PLY reader (tests/support/ply_reader.h).
#include <gtest/gtest.h>
#include <pcl/PolygonMesh.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <sstream>

#include "opo/apps/cli.h"
#include "opo/core/json.h"
#include "support/ply_reader.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

// The ellipsoid's vertices are written as float: on its surface to float precision.
constexpr double kSurfaceTol = 1e-5;
// Most voxels of a coloured recording end points of coloured pixels; the rest (carved and
// re-hit at another voxel's key) keep the grey of no colour.
constexpr double kMinColouredShare = 0.9;
constexpr std::uint32_t kNoColour = 0x808080;

const fs::path& cabinet_map() {
  static const fs::path out = [] {
    const fs::path d = fs::path(::testing::TempDir()) / "exports_cabinet";
    fs::remove_all(d);
    std::ostringstream o, e;
    const int code = apps::run_cli({"map", "--dataset", std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet",
                                    "--use-groundtruth-poses", "--out", d.string()},
                                   o, e);
    EXPECT_EQ(code, 0) << e.str();
    return d;
  }();
  return out;
}

TEST(Exports, MapCloudIsColouredAndReadsTheSameInPclAndAnotherReader) {
  const fs::path out = cabinet_map();
  pcl::PointCloud<pcl::PointXYZRGB> ply_pcl, pcd_pcl;
  ASSERT_EQ(pcl::io::loadPLYFile((out / "map.ply").string(), ply_pcl), 0);
  ASSERT_EQ(pcl::io::loadPCDFile((out / "map.pcd").string(), pcd_pcl), 0);
  ASSERT_GT(ply_pcl.size(), 10000u);
  EXPECT_EQ(pcd_pcl.size(), ply_pcl.size());
  std::string error;
  const test::Ply ply = test::read_ply((out / "map.ply").string(), &error);
  ASSERT_TRUE(error.empty()) << error;
  const test::PlyElement* v = ply.element("vertex");
  ASSERT_NE(v, nullptr);
  ASSERT_EQ(v->count, ply_pcl.size());
  const int x = v->index("x"), r = v->index("red"), g = v->index("green"), b = v->index("blue");
  ASSERT_TRUE(x >= 0 && r >= 0 && g >= 0 && b >= 0);
  std::size_t coloured = 0;
  for (std::size_t i = 0; i < v->count; ++i) {
    const auto& row = v->scalars[i];
    ASSERT_EQ(row[x], ply_pcl[i].x);
    ASSERT_EQ(row[r], ply_pcl[i].r);
    ASSERT_EQ(row[g], ply_pcl[i].g);
    ASSERT_EQ(row[b], ply_pcl[i].b);
    EXPECT_TRUE(pcd_pcl[i].r == ply_pcl[i].r && pcd_pcl[i].g == ply_pcl[i].g && pcd_pcl[i].b == ply_pcl[i].b) << i;
    const std::uint32_t rgb = (std::uint32_t(row[r]) << 16) | (std::uint32_t(row[g]) << 8) | std::uint32_t(row[b]);
    coloured += rgb != kNoColour;
  }
  EXPECT_GE(static_cast<double>(coloured) / v->count, kMinColouredShare);
}

TEST(Exports, ObjectCloudsAreColoured) {
  const fs::path out = cabinet_map();
  auto objects = json::load_file((out / "objects.json").string());
  ASSERT_TRUE(objects.is_ok());
  ASSERT_GE((*objects)["objects"].size(), 1u);
  for (const auto& o : (*objects)["objects"]) {
    const fs::path f = out / "objects" / (o["id"].get<std::string>() + ".ply");
    pcl::PointCloud<pcl::PointXYZRGB> c;
    ASSERT_EQ(pcl::io::loadPLYFile(f.string(), c), 0) << f;
    EXPECT_EQ(c.size(), o["n_points"].get<std::size_t>());
    std::string error;
    const test::Ply ply = test::read_ply(f.string(), &error);
    ASSERT_TRUE(error.empty()) << error;
    EXPECT_EQ(ply.element("vertex")->count, c.size());
    EXPECT_GE(ply.element("vertex")->index("red"), 0);
  }
}

TEST(Exports, EllipsoidMeshCarriesTheObjectIdsAndLiesOnTheEllipsoids) {
  const fs::path out = cabinet_map();
  auto objects = json::load_file((out / "objects.json").string());
  ASSERT_TRUE(objects.is_ok());
  pcl::PolygonMesh mesh;
  ASSERT_EQ(pcl::io::loadPLYFile((out / "ellipsoids.ply").string(), mesh), 0);
  std::string error;
  const test::Ply ply = test::read_ply((out / "ellipsoids.ply").string(), &error);
  ASSERT_TRUE(error.empty()) << error;
  const test::PlyElement* v = ply.element("vertex");
  const test::PlyElement* f = ply.element("face");
  ASSERT_TRUE(v && f);
  EXPECT_EQ(mesh.polygons.size(), f->count);
  EXPECT_EQ(static_cast<std::size_t>(mesh.cloud.width) * mesh.cloud.height, v->count);
  bool pcl_has_id = false;
  for (const auto& field : mesh.cloud.fields) pcl_has_id |= field.name == "object_id";
  EXPECT_TRUE(pcl_has_id);
  const int id = v->index("object_id");
  ASSERT_GE(id, 0);
  std::map<int, int> vertices_per_object;
  for (const auto& o : (*objects)["objects"]) {
    const int oid = std::stoi(o["id"].get<std::string>());
    const auto& e = o["ellipsoid"];
    const Eigen::Vector3d c(e["center"][0].get<double>(), e["center"][1].get<double>(), e["center"][2].get<double>());
    const Eigen::Quaterniond q(e["rotation_xyzw"][3].get<double>(), e["rotation_xyzw"][0].get<double>(),
                               e["rotation_xyzw"][1].get<double>(), e["rotation_xyzw"][2].get<double>());
    const Eigen::Vector3d radii(e["radii"][0].get<double>(), e["radii"][1].get<double>(), e["radii"][2].get<double>());
    for (std::size_t i = 0; i < v->count; ++i) {
      if (static_cast<int>(v->scalars[i][id]) != oid) continue;
      ++vertices_per_object[oid];
      const Eigen::Vector3d p(v->scalars[i][0], v->scalars[i][1], v->scalars[i][2]);
      const Eigen::Vector3d u = (q.toRotationMatrix().transpose() * (p - c)).cwiseQuotient(radii);
      EXPECT_NEAR(u.norm(), 1.0, kSurfaceTol * (1.0 + c.norm() / radii.minCoeff())) << "vertex " << i;
    }
    EXPECT_GT(vertices_per_object[oid], 100);
  }
  EXPECT_EQ(vertices_per_object.size(), (*objects)["objects"].size());
  for (std::size_t k = 0; k < f->count; ++k) {
    ASSERT_EQ(f->lists[k][0].size(), 3u);
    for (double i : f->lists[k][0]) ASSERT_LT(static_cast<std::size_t>(i), v->count);
  }
}

}  // namespace
}  // namespace opo
