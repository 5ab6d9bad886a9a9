#include "opo/mapping/occupancy_map.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

#include "opo/datasets/tum.h"
#include "opo/planning/distance_field.h"

namespace opo {
namespace {

TEST(OccupancyMap, FusesTheCabinetAndLoadsBack) {
  auto ds = open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet");
  ASSERT_TRUE(ds.is_ok());
  OccupancyMapConfig cfg;
  cfg.resolution_m = 0.05;
  OccupancyMap map(cfg);
  for (std::size_t i = 0; i < ds->frames.size(); i += 6) {
    auto f = load_tum_frame(*ds, i);
    ASSERT_TRUE(f.is_ok());
    map.insert(depth_to_cloud(*f, ds->intrinsics), *f->T_world_camera);
  }
  EXPECT_GT(map.num_occupied(), 2000u);
  // The camera path is free space.
  for (std::size_t i = 0; i < ds->frames.size(); i += 6) {
    EXPECT_EQ(map.query(ds->frames[i].T_world_camera->translation()), 0) << "frame " << i;
  }
  const std::string bt = ::testing::TempDir() + "/cabinet.bt";
  ASSERT_TRUE(map.write(bt).is_ok());
  double res = 0;
  auto back = load_octomap_occupied(bt, -1e9, &res);  // an independent OctoMap reader path
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_NEAR(res, 0.05, 1e-9);
  // .bt stores maximum-likelihood occupancy and prunes: counts agree to a few percent.
  EXPECT_NEAR(double(back->size()), double(map.num_occupied()), 0.05 * map.num_occupied());
  ASSERT_TRUE(map.write(::testing::TempDir() + "/cabinet.ot").is_ok());
  EXPECT_FALSE(map.write("/nonexistent/dir/map.bt").is_ok());
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The fast discretized insertion (bit sets over the scan's key box) against stock OctoMap's
// insertPointCloud(discretize = true, lazy) on the same points: the full .ot files (every
// node's log-odds) must be byte-identical - with rays ending at surfaces, rays truncated at the
// maximum range, and a far point that makes the key box too large (OctoMap's own path).
TEST(OccupancyMap, FastInsertionEqualsStockOctoMap) {
  auto ds = open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet");
  ASSERT_TRUE(ds.is_ok());
  for (const double max_range : {5.0, 1.2}) {
    for (const bool far_point : {false, true}) {
      OccupancyMapConfig cfg;
      cfg.resolution_m = 0.05;
      cfg.max_range_m = max_range;
      cfg.pixel_stride = 3;
      OccupancyMap map(cfg);
      octomap::OcTree stock(cfg.resolution_m);
      for (std::size_t i = 0; i < ds->frames.size(); i += 7) {
        auto f = load_tum_frame(*ds, i);
        ASSERT_TRUE(f.is_ok());
        PointCloud cloud = depth_to_cloud(*f, ds->intrinsics);
        const Eigen::Isometry3d T = *f->T_world_camera;
        if (far_point) cloud.points[cloud.points.size() / 2] = T.inverse().cast<float>() * Eigen::Vector3f(900, 900, 900);
        map.insert(cloud, T);
        // The same points as OccupancyMap::insert makes of the cloud (stride, float transform).
        octomap::Pointcloud pc;
        const Eigen::Matrix3f R = T.linear().cast<float>();
        const Eigen::Vector3f t = T.translation().cast<float>();
        for (std::size_t k = 0; k < cloud.size(); ++k) {
          if (((k % cloud.width) % cfg.pixel_stride) || ((k / cloud.width) % cfg.pixel_stride)) continue;
          const Eigen::Vector3f& p = cloud.points[k];
          if (!p.allFinite()) continue;
          const Eigen::Vector3f w = R * p + t;
          pc.push_back(w.x(), w.y(), w.z());
        }
        stock.insertPointCloud(pc, octomap::point3d(t.x(), t.y(), t.z()), max_range, true, true);
      }
      stock.updateInnerOccupancy();
      const std::string a = ::testing::TempDir() + "/fast.ot", b = ::testing::TempDir() + "/stock.ot";
      ASSERT_TRUE(map.write(a).is_ok());
      ASSERT_TRUE(stock.write(b));
      const std::string fa = file_bytes(a), fb = file_bytes(b);
      EXPECT_GT(stock.getNumLeafNodes(), 10000u);
      EXPECT_EQ(map.num_leaves(), stock.getNumLeafNodes()) << "max range " << max_range << ", far point " << far_point;
      EXPECT_TRUE(fa == fb) << "max range " << max_range << ", far point " << far_point << ": .ot files differ ("
                            << fa.size() << " vs " << fb.size() << " bytes)";
    }
  }
}

// take_newly_occupied() against the slow reference: the occupied centres after an insertion
// that were not occupied before it.
TEST(OccupancyMap, NewlyOccupiedVoxelsAreTheSetDifference) {
  auto ds = open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet");
  ASSERT_TRUE(ds.is_ok());
  OccupancyMapConfig cfg;
  cfg.pixel_stride = 3;
  OccupancyMap map(cfg);
  auto insert = [&](std::size_t i) {
    auto f = load_tum_frame(*ds, i);
    ASSERT_TRUE(f.is_ok());
    map.insert(depth_to_cloud(*f, ds->intrinsics), *f->T_world_camera);
  };
  auto keys = [&](const std::vector<Eigen::Vector3d>& centres) {
    std::set<std::array<long, 3>> out;
    for (const Eigen::Vector3d& c : centres)
      out.insert({std::lround(std::floor(c.x() / cfg.resolution_m)), std::lround(std::floor(c.y() / cfg.resolution_m)),
                  std::lround(std::floor(c.z() / cfg.resolution_m))});
    return out;
  };
  insert(0);
  map.track_changes();
  EXPECT_TRUE(map.take_newly_occupied().empty());  // nothing inserted since
  for (const std::size_t frame : {std::size_t{20}, std::size_t{40}, ds->frames.size() - 1}) {
    const auto before = keys(map.occupied_centers());
    insert(frame);
    const auto after = keys(map.occupied_centers());
    std::set<std::array<long, 3>> expected;
    std::set_difference(after.begin(), after.end(), before.begin(), before.end(),
                        std::inserter(expected, expected.end()));
    const auto taken = keys(map.take_newly_occupied());
    EXPECT_GT(expected.size(), 10u) << "frame " << frame << ": the test needs new occupied space";
    EXPECT_EQ(taken, expected) << "frame " << frame;
    EXPECT_TRUE(map.take_newly_occupied().empty());  // taken once
  }
}

}  // namespace
}  // namespace opo

namespace opo {
namespace {

// A contact marks its voxels occupied without a ray: each queries occupied, counts among the
// occupied centres and is reported as newly occupied; a depth ray through one later frees it.
TEST(OccupancyMap, MarkedVoxelsAreOccupiedUntilARaySeesThrough) {
  OccupancyMapConfig cfg;
  OccupancyMap map(cfg);
  map.track_changes();
  const std::vector<Eigen::Vector3d> felt = {{1.0, 0.0, 0.5}, {1.0, 0.1, 0.5}, {1.0, 0.2, 0.5}};
  map.mark_occupied(felt);
  EXPECT_EQ(map.num_occupied(), felt.size());
  for (const Eigen::Vector3d& p : felt) EXPECT_EQ(map.query(p), 1);
  EXPECT_EQ(map.take_newly_occupied().size(), felt.size());
  // Rays from the origin along +x, ending 1 m behind the first marked voxel: it is freed after
  // enough misses (the tree's clamping bound takes several).
  PointCloud c;
  c.points = {{2.0f, 0.0f, 1.0f}};
  c.width = 1;
  const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d through(1.0, 0.0, 0.5);
  constexpr int kRays = 20;
  for (int k = 0; k < kRays; ++k) map.insert(c, T);
  EXPECT_EQ(map.query(through), 0);
  EXPECT_EQ(map.query(felt[2]), 1);
}

// Two points in one voxel, one in another, one without colour; the camera at the origin.
PointCloud coloured_points() {
  PointCloud c;
  c.points = {{1.01f, 0.01f, 0.01f}, {1.02f, 0.02f, 0.02f}, {1.01f, 1.01f, 0.01f}};
  c.rgba = {0xFF102030u, 0xFF304050u, 0xFFFF0000u};
  c.width = 3;
  return c;
}

TEST(OccupancyMap, VoxelColourIsTheMeanOfItsPoints) {
  OccupancyMapConfig cfg;
  cfg.pixel_stride = 1;
  OccupancyMap map(cfg);
  map.insert(coloured_points(), Eigen::Isometry3d::Identity());
  EXPECT_EQ(map.colour_at({1.01, 0.01, 0.01}), 0x203040u);  // (0x10 + 0x30) / 2, ...
  EXPECT_EQ(map.colour_at({1.01, 1.01, 0.01}), 0xFF0000u);
  EXPECT_EQ(map.colour_at({0.5, 0.0, 0.0}), OccupancyMap::kNoColour);  // free space, no endpoint
  const auto centres = map.occupied_centers();
  const auto colours = map.occupied_colours();
  ASSERT_EQ(colours.size(), centres.size());
  for (std::size_t i = 0; i < centres.size(); ++i) EXPECT_EQ(colours[i], map.colour_at(centres[i]));
  cfg.fuse_colour = false;
  OccupancyMap plain(cfg);
  plain.insert(coloured_points(), Eigen::Isometry3d::Identity());
  for (std::uint32_t c : plain.occupied_colours()) EXPECT_EQ(c, OccupancyMap::kNoColour);
  EXPECT_EQ(plain.occupied_centers(), centres);  // colour does not change the occupancy
}

}  // namespace
}  // namespace opo
