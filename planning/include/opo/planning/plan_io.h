// Plan outputs (plan.json, camera.tum) and reading a target from an objects.json.
#pragma once

#include <string>

#include "opo/planning/plan_metrics.h"
#include "opo/planning/planner.h"
#include "opo/planning/timing.h"

namespace opo {

// plan.json: the object, every state with its phase, the executed timing, the metrics whole
// and per phase (metrics_by_phase), the solver's summary.
std::string plan_to_json(const Kinematics& kin, const Plan& plan, const ObservationTarget& target,
                         const TimedTrajectory& timing, const PlanMetrics& metrics,
                         const PlanPhaseMetrics& phases);
// Camera trajectory at executed times, TUM format (t tx ty tz qx qy qz qw).
std::string camera_trajectory_tum(const Kinematics& kin, const Trajectory& traj,
                                  const TimedTrajectory& timing);
std::string metrics_to_json_text(const PlanMetrics& m);

// The object with `id` from an objects.json (schema of `opo map`): its box and ellipsoid.
Result<ObservationTarget> load_target_from_objects_json(const std::string& path, const std::string& id);

}  // namespace opo
