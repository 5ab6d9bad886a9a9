// Generated scenes: a room of 6-18 m per side at any angle to the world frame
// (sometimes L-shaped), 1-6 clusters of furniture from the vendored meshes at any yaw (a single
// piece, a table with chairs, a desk with its chair, a pair of nightstands), and the robot at a
// random free pose facing any way. A seed gives one scene, byte for byte; only scenes that pass
// check_scene are returned (the generator draws again until one does).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "opo/core/config.h"
#include "opo/core/status.h"

namespace opo {

// A user's own mesh, placed as a single-piece cluster like the bundled furniture.
struct GeneratorMesh {
  std::string mesh;   // a mesh file assimp reads (metres, +z up)
  std::string label;  // its class
  double scale_min = 1.0, scale_max = 1.0;
  Status validate() const;
};
void read_config(const yaml::Reader& r, GeneratorMesh* c);
void write_config(ConfigWriter& w, const GeneratorMesh& c);

struct SceneGeneratorConfig {
  double min_side_m = 6.0, max_side_m = 18.0;  // the room's bounding rectangle
  double l_shape_probability = 0.3;            // a corner cut out of the rectangle
  int min_clusters = 1, max_clusters = 6;
  double scale_jitter = 0.1;                   // meshes scaled by 1 +- this
  int max_attempts = 100;                      // draws of the layout before giving up
  std::vector<GeneratorMesh> meshes;           // added to the single pieces
  Status validate() const;
};
void read_config(const yaml::Reader& r, SceneGeneratorConfig* c);
void write_config(ConfigWriter& w, const SceneGeneratorConfig& c);
// Reads a generator YAML (these keys at the top level; `meshes: [{mesh, label, scale_min,
// scale_max}, ...]`) into *c; errors name file:line:key.
Status load_generator_config(const std::string& path, SceneGeneratorConfig* c);

// The scene as YAML (the scene schema; mesh and robot paths absolute, from `datasets_dir` and
// `robot_config`), named "generated_<seed>".
Result<std::string> generate_scene_yaml(std::uint64_t seed, const SceneGeneratorConfig& config,
                                        const std::string& datasets_dir, const std::string& robot_config);

}  // namespace opo
