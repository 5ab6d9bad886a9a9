// Plans the bundled bedroom's bed (the README's `opo plan` example) through the installed
// opo::planning library, with the installed robot model, and checks the plan.
#include <cmath>
#include <iostream>
#include <memory>

#include "opo/planning/plan_metrics.h"
#include "opo/planning/planner.h"
#include "opo/planning/timing.h"
#include "opo/robot/robot_model.h"

int main() {
  auto robot = opo::load_robot_yaml(std::string(OPO_DATA_DIR) + "/robot/config/wam_diffdrive.yaml");
  if (!robot) {
    std::cerr << "plan_bed: " << robot.status().message() << "\n";
    return 1;
  }
  auto kin = std::make_shared<const opo::Kinematics>(*robot);
  opo::GravityBox bed;
  bed.center = Eigen::Vector3d(0.0, 0.0, 0.63);
  bed.extent = Eigen::Vector3d(2.04, 2.00, 1.26);
  opo::PlanRequest request;
  request.target = opo::ObservationTarget::from_box(bed);
  const opo::PlannerConfig config;
  auto plan = opo::plan_observation(kin, request, config, opo::PlanMethod::kOpo);
  if (!plan) {
    std::cerr << "plan_bed: " << plan.status().message() << "\n";
    return 1;
  }
  const opo::TimedTrajectory timing = opo::time_parameterize(*kin, plan->trajectory);
  const opo::PlanMetrics m =
      opo::evaluate_plan(*kin, plan->trajectory, timing, request.target, nullptr, plan->planning_time_s);
  std::cout << "plan_bed: " << plan->trajectory.size() << " states, completeness " << m.completeness_rate
            << ", chassis path " << m.chassis_path_length_m << " m, execution " << m.execution_time_s << " s\n";
  // The bed from the default start is framed completely nearly everywhere (tests/planning).
  constexpr double kMinCompleteness = 0.9;
  const bool ok =
      std::isfinite(m.execution_time_s) && m.completeness_rate >= kMinCompleteness && m.collision_count == 0;
  return ok ? 0 : 1;
}
