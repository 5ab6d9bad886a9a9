// The rules every simulator scene must satisfy for an active-mapping run to be meaningful, checked
// on a 2-D grid of the floor: objects do not overlap, the robot's start is free, every cluster is
// reachable by the chassis with clearance, and every object is visible from some reachable pose.
// The scene generator keeps only scenes that pass; a hand-made scene can be checked the same way.
#pragma once

#include "opo/core/status.h"
#include "opo/sim/scene.h"

namespace opo {

struct SceneCheckConfig {
  double grid_m = 0.1;             // floor cells
  double clearance_m = 0.1;        // beyond the chassis footprint, to walls and objects
  double max_reach_distance_m = 2.5;  // a cluster is reachable when a reachable pose is this near
  double max_view_distance_m = 4.0;  // a pose sees an object within this distance, in line of sight
  double overlap_tolerance_m = 0.02;  // boxes may touch by this much (meshes' boxes are not tight)
};

// Ok, or the first rule broken, naming the objects or the start (invalid_argument).
Status check_scene(const Scene& scene, const SceneCheckConfig& config = SceneCheckConfig());

}  // namespace opo
