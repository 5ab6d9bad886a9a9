#include "opo/mapping/occupancy_map.h"

#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace opo
