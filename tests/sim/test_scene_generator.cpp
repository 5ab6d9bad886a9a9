// The scene generator: deterministic per seed, and every scene it returns loads and passes
// check_scene.
#include "opo/sim/scene_generator.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "opo/sim/scene.h"
#include "opo/sim/scene_check.h"

namespace opo {
namespace {

namespace fs = std::filesystem;
const std::string kRobot = std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml";
constexpr int kSeeds = 200;

TEST(SceneGenerator, ASeedGivesTheSameSceneByteForByte) {
  const SceneGeneratorConfig cfg;
  auto a = generate_scene_yaml(7, cfg, OPO_DATASETS_DIR, kRobot);
  auto b = generate_scene_yaml(7, cfg, OPO_DATASETS_DIR, kRobot);
  auto c = generate_scene_yaml(8, cfg, OPO_DATASETS_DIR, kRobot);
  ASSERT_TRUE(a.is_ok() && b.is_ok() && c.is_ok()) << a.status().message();
  EXPECT_EQ(*a, *b);
  EXPECT_NE(*a, *c);
}

TEST(SceneGenerator, EverySceneOfManySeedsIsValid) {
  const SceneGeneratorConfig cfg;
  const fs::path p = fs::path(::testing::TempDir()) / "opo_generated_check.yaml";
  int l_shaped = 0, objects = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    auto yaml = generate_scene_yaml(static_cast<std::uint64_t>(seed), cfg, OPO_DATASETS_DIR, kRobot);
    ASSERT_TRUE(yaml.is_ok()) << "seed " << seed << ": " << yaml.status().message();
    { std::ofstream(p) << *yaml; }
    auto sc = load_scene(p.string());
    ASSERT_TRUE(sc.is_ok()) << "seed " << seed << ": " << sc.status().message();
    const Status s = check_scene(*sc);
    EXPECT_TRUE(s.is_ok()) << "seed " << seed << ": " << s.message();
    EXPECT_FALSE(sc->room_is_rectangle);
    const Eigen::Vector2d span = sc->room_max - sc->room_min;
    EXPECT_GE(span.minCoeff(), cfg.min_side_m - 1e-9) << "seed " << seed;  // a rotated rectangle's box is larger
    EXPECT_LE(span.maxCoeff(), std::sqrt(2.0) * cfg.max_side_m + 1e-9) << "seed " << seed;
    EXPECT_GE(sc->objects.size(), 1u);
    l_shaped += sc->room_polygon.size() == 6;
    objects += static_cast<int>(sc->objects.size());
  }
  EXPECT_GT(l_shaped, kSeeds / 10);  // the L-shapes do occur
  ::testing::Test::RecordProperty("objects", objects);
  ::testing::Test::RecordProperty("l_shaped", l_shaped);
}

}  // namespace
}  // namespace opo
