// Top-view figure of a plan (OpenCV inside plan_figure.cpp only).
#pragma once

#include <string>
#include <vector>

#include "opo/planning/plan_metrics.h"
#include "opo/planning/planner.h"

namespace opo::apps {

// PNG bytes: object box and ellipsoid, chassis path, camera frustums every few states, and a
// side strip of per-state completeness / self-observation / camera speed.
std::vector<unsigned char> render_plan_png(const Kinematics& kin, const Plan& plan,
                                           const ObservationTarget& target,
                                           const PlanMetrics& metrics, const std::string& title);

}  // namespace opo::apps
