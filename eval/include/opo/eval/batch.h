// Batch evaluation's job list: every (scene, seed, method) of a batch is one independent job,
// named by a stable id, run into its own folder, and sliced into shards for several machines.
// docs/evaluation.md describes the layout of a batch folder.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "opo/core/status.h"

namespace opo {

struct EvalJob {
  std::string scene;   // a bundled scene's name, a scene file, or generated:N
  std::uint64_t seed = 1;
  std::string method;  // opo | orbit
  // Stable folder name: the scene (a file: its name without folder and .yaml) with every
  // character outside [A-Za-z0-9._-] replaced by '-', then "_seed<N>_<method>"
  // (generated:3 seed 1 orbit -> generated-3_seed1_orbit; rooms/study.yaml -> study_seed1_opo).
  std::string id() const;
};

// A scene of the batch and, when it names its own, its seeds ("bedroom@1-3").
struct EvalSceneSpec {
  std::string scene;
  std::vector<std::uint64_t> seeds;  // empty: the batch's --seeds
};
// "bedroom@1-3,suv,generated:1-20" -> bedroom (seeds 1-3), suv, generated:1 ... generated:20
// (order kept, duplicates rejected). `flag` names the option in error messages.
Result<std::vector<EvalSceneSpec>> parse_scene_list(const std::string& text, const std::string& flag);
// "1-3,7" -> 1, 2, 3, 7.
Result<std::vector<std::uint64_t>> parse_seed_list(const std::string& text, const std::string& flag);
// "opo,orbit"; each one of opo, orbit.
Result<std::vector<std::string>> parse_method_list(const std::string& text, const std::string& flag);

// Each scene x its seeds (or `seeds`) x methods, scene-major. Two scenes whose ids collide are
// rejected.
Result<std::vector<EvalJob>> make_jobs(const std::vector<EvalSceneSpec>& scenes, const std::vector<std::uint64_t>& seeds,
                                       const std::vector<std::string>& methods);

// Shard K of N (1-based): "K/N".
struct Shard {
  int index = 1, count = 1;
};
Result<Shard> parse_shard(const std::string& text, const std::string& flag);
// The jobs of one shard: job i (0-based) belongs to shard i mod N + 1, so a scene's seeds and
// methods, whose run times are alike, spread over the shards.
std::vector<EvalJob> shard_jobs(const std::vector<EvalJob>& jobs, const Shard& shard);

}  // namespace opo
