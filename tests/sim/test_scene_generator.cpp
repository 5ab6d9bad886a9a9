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

namespace opo {
namespace {

TEST(SceneGenerator, AUsersMeshesJoinTheSinglePieces) {
  const fs::path cfg_path = fs::path(::testing::TempDir()) / "opo_generator_meshes.yaml";
  std::ofstream(cfg_path) << "max_clusters: 4\nmeshes:\n  - mesh: " << OPO_DATASETS_DIR
                          << "/meshes/aws_Vase_01/aws_Vase_01_visual.DAE\n    label: vase\n    scale_min: 2.0\n"
                             "    scale_max: 2.5\n";
  SceneGeneratorConfig cfg;
  ASSERT_TRUE(load_generator_config(cfg_path.string(), &cfg).is_ok());
  ASSERT_EQ(cfg.meshes.size(), 1u);
  int vases = 0;
  for (int seed = 1; seed <= 30; ++seed) {
    auto yaml = generate_scene_yaml(static_cast<std::uint64_t>(seed), cfg, OPO_DATASETS_DIR, kRobot);
    ASSERT_TRUE(yaml.is_ok()) << yaml.status().message();
    auto sc = parse_scene(*yaml, "generated", OPO_DATASETS_DIR);
    ASSERT_TRUE(sc.is_ok()) << sc.status().message();
    for (const auto& o : sc->objects) {
      if (o.label != "vase") continue;
      ++vases;
      EXPECT_GE(o.scale, 2.0);
      EXPECT_LE(o.scale, 2.5);
    }
  }
  EXPECT_GT(vases, 0);
  std::ofstream(cfg_path) << "meshes:\n  - mesh: x.dae\n    scale_min: 2.0\n";
  SceneGeneratorConfig bad;
  const Status s = load_generator_config(cfg_path.string(), &bad);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("opo_generator_meshes.yaml:2:5: meshes[0]: label: names no label"), std::string::npos)
      << s.message();
}

}  // namespace
}  // namespace opo
