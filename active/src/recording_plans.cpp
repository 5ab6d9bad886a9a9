// Plans for a mapped recording (recording_plans.h).
#include "opo/active/recording_plans.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "opo/core/config_fields.h"

namespace opo {
namespace {

using namespace config;

template <class C, class V>
void visit_run(C& c, V& v) {
  v("floor", c.floor);
  v("floor_frames", c.floor_frames, in(1, 10000));
  v("floor_pixel_stride", c.floor_pixel_stride, in(1, 64));
  v("well_observed_share", c.well_observed_share, in(0.0, 1.01));
  v("surface_samples", c.surface_samples, in(10, 100000));
  v("max_plans", c.max_plans, in(0, 1000));
}

}  // namespace

OPO_CONFIG_IO(RunConfig, visit_run)

ClusterCoverage cluster_coverage(const OccupancyMap& map, double resolution_m, const GravityBox& box, int samples) {
  ClusterCoverage cov;
  const Ellipsoid e = ObservationTarget::from_box(box).ellipsoid;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const double step = 0.5 * resolution_m;
  const double max_t = 0.5 * box.extent.norm() + 3.0 * resolution_m;
  for (int i = 0; i < samples; ++i) {
    // Fibonacci lattice on the unit sphere, mapped onto the ellipsoid.
    const double z = 1.0 - 2.0 * (i + 0.5) / samples;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const Eigen::Vector3d u(r * std::cos(golden * i), r * std::sin(golden * i), z);
    const Eigen::Vector3d p = e.center + e.rotation * e.radii.cwiseProduct(u);
    const Eigen::Vector3d n = (e.rotation * u.cwiseQuotient(e.radii)).normalized();
    if (n.z() < -0.866) continue;  // the underside
    ++cov.samples;
    for (double t = 0.0; t <= max_t; t += step) {
      const Eigen::Vector3d q = p + t * n;
      if (box.signed_distance(q) > 2.0 * resolution_m) break;
      if (map.query(q) == 0) {
        ++cov.observed;
        break;
      }
    }
  }
  return cov;
}

std::shared_ptr<const DistanceField> obstacle_field(const OccupancyMap& map, const ActiveConfig& active,
                                                    const PlannerConfig& planner, const Workspace& workspace) {
  std::vector<Eigen::Vector3d> occ;
  const double min_z = std::max(planner.floor_clearance_m, active.obstacle_min_height_m);
  for (const Eigen::Vector3d& p : map.occupied_centers())
    if (p.z() > min_z) occ.push_back(p);
  if (occ.empty()) return nullptr;
  const Eigen::Vector3d margin(active.workspace_margin_m, active.workspace_margin_m, 0.0);
  return std::make_shared<DistanceField>(occ, workspace.min - margin, workspace.max + margin, active.obstacle_voxel_m);
}

bool cluster_confirmed(const ObjectMap& objects, const ObjectCluster& c, int min_observations) {
  for (const auto& o : objects.objects())
    if (o.n_observations >= min_observations &&
        std::find(c.object_ids.begin(), c.object_ids.end(), o.id) != c.object_ids.end())
      return true;
  return false;
}

Eigen::Vector3d chassis_under_camera(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d ahead = T.linear().col(2);
  return {T.translation().x(), T.translation().y(), std::atan2(ahead.y(), ahead.x())};
}

Result<std::vector<ClusterPlan>> plan_recording(std::shared_ptr<const Kinematics> kin, const OccupancyMap& map,
                                                double resolution_m, const ObjectMap& objects,
                                                const Eigen::Vector3d& start, const RunConfig& run,
                                                const ActiveConfig& active, const PlannerConfig& planner,
                                                const std::function<void(const std::string&)>& progress) {
  if (Status s = run.validate(); !s) return s;
  std::vector<ClusterPlan> out;
  for (const ObjectCluster& c : objects.clusters(active.cluster_min_observations)) {
    ClusterPlan cp;
    cp.cluster = c;
    cp.target = ObservationTarget::from_box(c.box);
    cp.coverage = cluster_coverage(map, resolution_m, c.box, run.surface_samples);
    if (!cluster_confirmed(objects, c, active.min_observations_for_target)) cp.status = "unconfirmed";
    else if (cp.coverage.share() >= run.well_observed_share) cp.status = "well observed";
    out.push_back(std::move(cp));
  }
  // The planner's world: the map's extent, floor to above its highest voxel.
  Workspace ws;
  ws.min = Eigen::Vector3d(start.x(), start.y(), -0.2);
  ws.max = Eigen::Vector3d(start.x(), start.y(), 2.5);
  for (const Eigen::Vector3d& p : map.occupied_centers()) {
    ws.min = ws.min.cwiseMin(Eigen::Vector3d(p.x(), p.y(), ws.min.z()));
    ws.max = ws.max.cwiseMax(Eigen::Vector3d(p.x(), p.y(), p.z() + 0.3));
  }
  const std::shared_ptr<const DistanceField> field = obstacle_field(map, active, planner, ws);

  Eigen::Vector3d pose = start;
  std::optional<JointVector> joints;
  int order = 0;
  for (;;) {
    // Nearest cluster still waiting, from where the robot is.
    ClusterPlan* next = nullptr;
    double best = 1e300;
    for (ClusterPlan& cp : out) {
      if (!cp.status.empty()) continue;
      const double d = (cp.cluster.box.center.head<2>() - pose.head<2>()).norm();
      if (d < best) {
        best = d;
        next = &cp;
      }
    }
    if (!next) break;
    if (order >= run.max_plans) {
      next->status = "over max_plans";
      continue;
    }
    PlanRequest req;
    req.target = next->target;
    req.start_pose = pose;
    req.start_joints = joints;
    req.map = field;
    next->map = field;
    next->order = order++;
    auto plan = plan_observation(kin, req, planner, active.method);
    if (!plan) {
      if (plan.status().code() != StatusCode::kInfeasible) return plan.status();
      next->status = plan.status().message();
      if (progress) progress("cluster " + std::to_string(next->cluster.id) + ": not planned: " + next->status);
      continue;
    }
    next->status = "planned";
    if (progress) {
      std::ostringstream os;
      os << "cluster " << next->cluster.id << " (" << best << " m away, observed " << std::lround(100 * next->coverage.share())
         << " %): " << plan->trajectory.size() << " states in " << plan->planning_time_s << " s, "
         << (plan->complete ? "complete" : "incomplete: " + plan->incomplete_reason);
      progress(os.str());
    }
    const StateVector& last = plan->trajectory.states.back();
    const RobotConfig q = state_config(last);
    pose = q.head<3>();
    joints = JointVector(q.tail<kNumJoints>());
    next->plan = std::move(*plan);
  }
  return out;
}

}  // namespace opo
