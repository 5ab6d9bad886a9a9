#include "opo/sim/sim_robot.h"

#include <chrono>

#include "opo/core/config_fields.h"
#include "opo/planning/plan_metrics.h"
#include "opo/planning/timing.h"
#include "opo/sim/robot_body.h"

namespace opo {
namespace {

template <class C, class V>
void visit_sensor(C& c, V& v) {
  v("min_range_m", c.min_range_m, config::non_negative());
  v("max_range_m", c.max_range_m, config::positive());
  v.require(c.max_range_m > c.min_range_m, "max_range_m", "must exceed min_range_m");
  v("noise_coeff_per_m", c.noise_coeff_per_m, config::non_negative());
  v("dropout_cos", c.dropout_cos, config::in(0.0, 0.5));
  v("exposure_s", c.exposure_s, config::non_negative());
  v("blur_noisy_px", c.blur_noisy_px, config::non_negative());
  v("blur_invalid_px", c.blur_invalid_px, config::non_negative());
  v("report_truncated", c.report_truncated);
  v("truncation_border_px", c.truncation_border_px, config::non_negative());
  v("seed", c.seed);
}

template <class C, class V>
void visit_executor(C& c, V& v) {
  v("frame_rate_hz", c.frame_rate_hz, config::in(0.5, 60.0));
  v("odom_translation_noise", c.odom_translation_noise, config::non_negative());
  v("odom_yaw_noise_per_m", c.odom_yaw_noise_per_m, config::non_negative());
  v("odom_yaw_noise_per_rad", c.odom_yaw_noise_per_rad, config::non_negative());
  v("seed", c.seed);
}

template <class C, class V>
void visit_sim_robot(C& c, V& v) {
  v.choice("fidelity", c.fidelity, {"full", "quick"});
  v("image_scale", c.image_scale, config::in(0.1, 1.0));
  v("sensor", c.sensor);
  v("executor", c.executor);
  v("self_filter", c.self_filter);
  v("self_filter_padding_px", c.self_filter_padding_px, config::non_negative());
  v("physics", c.physics);
  v("contact_back_off_m", c.contact_back_off_m, config::in(0.0, 5.0));
}

}  // namespace

const char* sim_fidelity_name(SimFidelity f) { return f == SimFidelity::kQuick ? "quick" : "full"; }

OPO_CONFIG_IO(SensorModelConfig, visit_sensor)
OPO_CONFIG_IO(ExecutorConfig, visit_executor)
OPO_CONFIG_IO(SimRobotConfig, visit_sim_robot)

SimRobot::SimRobot(const Scene& scene, const SimRobotConfig& config)
    : scene_(scene), cfg_(config), kin_(std::make_shared<Kinematics>(scene.robot)), odom_(scene.start, config.executor) {
  renderer_.add_mesh(scene.room_mesh(), 0);
  instance_labels_.push_back("");
  for (std::size_t k = 0; k < scene.objects.size(); ++k) {
    renderer_.add_mesh(scene.objects[k].mesh_world, static_cast<std::uint16_t>(k + 1));
    instance_labels_.push_back(scene.objects[k].label);
  }
  renderer_.commit();
  collider_ = std::make_unique<MeshCollider>(scene);
  current_.head<3>() = scene.start;
  current_.tail<kNumJoints>() = scene.start_joints;
}

Trajectory SimRobot::moved_to_truth(Trajectory traj, const Eigen::Vector3d& planned_from) const {
  const Eigen::Vector3d truth = current_.head<3>();
  const double dyaw = truth.z() - planned_from.z();
  if ((truth - planned_from).norm() < 1e-12) return traj;
  const Eigen::Rotation2Dd R(dyaw);
  for (StateVector& s : traj.states) {
    const Eigen::Vector2d p = R * (s.head<2>() - planned_from.head<2>()) + truth.head<2>();
    const Eigen::Vector2d v = R * s.segment<2>(3);
    s.head<2>() = p;
    s[2] += dyaw;
    s.segment<2>(3) = v;
  }
  if (traj.view_target) {  // the viewed box moves with the plan
    GravityBox& b = *traj.view_target;
    b.center.head<2>() = R * (b.center.head<2>() - planned_from.head<2>()) + truth.head<2>();
    b.yaw_rad += dyaw;
  }
  return traj;
}

Eigen::Vector3d SimRobot::planned_point(const Eigen::Vector3d& truth, const Eigen::Vector3d& planned_from) const {
  const Eigen::Rotation2Dd R(planned_from.z() - truth_start_.z());
  Eigen::Vector3d out = truth;
  out.head<2>() = R * (truth.head<2>() - truth_start_.head<2>()) + planned_from.head<2>();
  return out;
}

RobotConfig SimRobot::planned_config(RobotConfig truth, const Eigen::Vector3d& planned_from) const {
  truth.head<2>() = planned_point(Eigen::Vector3d(truth.x(), truth.y(), 0.0), planned_from).head<2>();
  truth[2] += planned_from.z() - truth_start_.z();
  return truth;
}

SimTruthFrame SimRobot::truth_of(const ExecutedFrame& ef, const SensorStats& stats) const {
  SimTruthFrame t;
  t.config = ef.config_true;
  t.T_world_camera = ef.T_world_camera_true;
  t.T_world_camera_odom = ef.T_world_camera_odom;
  t.sensor = stats;
  const KinematicState ks = kin_->compute(ef.config_true);
  for (std::size_t i = 0; i < scene_.robot.spheres.size() && !t.collision; ++i)
    if (!scene_.robot.spheres[i].on_arm())
      t.collision = collider_->nearest(ks.sphere_centers_world[i], scene_.robot.spheres[i].radius_m).has_value();
  t.floor_contact = ks.T_world_camera.translation().z() < 0.0;
  for (std::size_t i = 0; i < scene_.robot.spheres.size(); ++i)
    t.floor_contact = t.floor_contact || sphere_through_floor(scene_.robot.spheres[i], ks.sphere_centers_world[i]);
  return t;
}

SimContact sim_contact(const Scene& scene, const MeshCollider& objects, const Kinematics& kin, const RobotConfig& c) {
  SimContact worst;
  // The deepest contact's sphere (or the chassis disc's centre), for its normal: against the
  // walls, or against the objects' meshes.
  bool into_wall = false;
  double radius = 0.0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  auto consider = [&](double depth, const char* body, const std::string& what, const Eigen::Vector3d& at, double r,
                      bool wall) {
    if (!(depth > worst.depth_m)) return;
    worst.depth_m = depth;
    worst.what = std::string(body) + " into " + what;
    into_wall = wall;
    radius = r;
    centre = at;
  };
  // Signed distance to the walls (negative outside the room).
  auto wall_distance = [&](const Eigen::Vector2d& p) {
    const double d = scene.distance_to_walls(p);
    return scene.in_room(p) ? d : -d;
  };
  const bool walls = scene.room_polygon.size() >= 3;
  const double r = scene.robot.chassis.footprint_radius_m;
  const Eigen::Vector2d p = c.head<2>();
  constexpr double kChassisContactHeightM = 0.1;  // the footprint disc's edge, near the floor
  if (walls)
    consider(r - wall_distance(p), "the chassis", "the wall", Eigen::Vector3d(p.x(), p.y(), kChassisContactHeightM), r,
             true);
  const KinematicState ks = kin.compute(c);
  for (std::size_t i = 0; i < scene.robot.spheres.size(); ++i) {
    const AvoidanceSphere& sp = scene.robot.spheres[i];
    const Eigen::Vector3d& w = ks.sphere_centers_world[i];
    const char* body = sp.on_arm() ? "the arm" : "the chassis";
    if (walls && sp.on_arm() && w.z() - sp.radius_m < scene.wall_height_m)
      consider(sp.radius_m - wall_distance(w.head<2>()), body, "the wall", w, sp.radius_m, true);
    if (const auto hit = objects.nearest(w, sp.radius_m))
      consider(sp.radius_m - hit->distance_m, body, "the " + scene.objects[static_cast<std::size_t>(hit->object)].label,
               w, sp.radius_m, false);
  }
  if (worst.depth_m > 0.0) {  // a contact: where, and which way out
    const double reach = 2.0 * radius;
    auto clearance = [&](const Eigen::Vector3d& q) {
      if (into_wall) return wall_distance(q.head<2>());
      const auto h = objects.nearest(q, reach);
      return h ? h->distance_m : reach;
    };
    constexpr double kStepM = 0.01;
    Eigen::Vector3d g;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * kStepM;
      g(k) = (clearance(centre + e) - clearance(centre - e)) / (2 * kStepM);
    }
    worst.normal = g.norm() > 1e-9 ? g.normalized() : Eigen::Vector3d::UnitZ();
    worst.point = centre - radius * worst.normal;
  }
  return worst;
}

Result<Execution> SimRobot::execute(const Trajectory& trajectory, const Eigen::Vector3d& planned_from,
                                    double min_duration_s, const RobotFrameHandler& on_frame) {
  using Clock = std::chrono::steady_clock;
  // Open loop from the true pose: the planned path moved by the estimate's error.
  truth_start_ = current_.head<3>();
  const Trajectory traj = moved_to_truth(trajectory, planned_from);
  TimedTrajectory timing = time_parameterize(*kin_, traj);
  if (timing.execution_time_s < min_duration_s && timing.execution_time_s > 0) {
    const double k = min_duration_s / timing.execution_time_s;
    for (double& t : timing.t_s) t *= k;
    timing.execution_time_s = min_duration_s;
  }
  const ChassisOdometry odom_before = odom_;
  const double clock_before = clock_;
  std::vector<ExecutedFrame> frames = execute_plan(*kin_, traj, timing, clock_, &next_frame_t_, cfg_.executor, &odom_);
  clock_ += timing.execution_time_s;
  Execution out;
  out.execution_time_s = timing.execution_time_s;
  std::size_t planned_frames = frames.size();  // frames of the trajectory itself (no backing off)
  if (cfg_.physics) {
    // The robot stops before the first frame that would go deeper into a wall or an object than
    // where it starts (a start already touching may back out); the frames after it never happen
    // and the odometry is replayed up to it.
    constexpr double kContactToleranceM = 1e-3;
    const double allowed = std::max(0.0, sim_contact(scene_, *collider_, *kin_, current_).depth_m) + kContactToleranceM;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const SimContact c = sim_contact(scene_, *collider_, *kin_, frames[k].config_true);
      if (c.depth_m <= allowed) continue;
      out.contact = c.what;
      out.contact_config = planned_config(k > 0 ? frames[k - 1].config_true : current_, planned_from);
      out.contact_point = planned_point(c.point, planned_from);
      Eigen::Vector3d normal = c.normal;
      normal.head<2>() = Eigen::Rotation2Dd(planned_from.z() - truth_start_.z()) * c.normal.head<2>();
      out.contact_normal = normal;
      next_frame_t_ = frames[k].t_s;
      frames.resize(k);
      planned_frames = k;
      odom_ = odom_before;
      for (const ExecutedFrame& ef : frames) odom_.update(ef.config_true.head<3>());
      clock_ = frames.empty() ? clock_before : frames.back().t_s;
      // Back out: retrace the executed configurations (free by the check above), last first.
      if (cfg_.contact_back_off_m > 0 && !frames.empty()) {
        Trajectory back;
        back.view_target = traj.view_target;
        double backed_m = 0.0;
        back.states.push_back(make_state(frames.back().config_true, RobotConfig::Zero()));
        for (int j = static_cast<int>(frames.size()) - 2; j >= -1 && backed_m < cfg_.contact_back_off_m; --j) {
          const RobotConfig& cj = j >= 0 ? frames[j].config_true : current_;
          backed_m += (cj.head<2>() - state_config(back.states.back()).head<2>()).norm();
          back.states.push_back(make_state(cj, RobotConfig::Zero()));
        }
        if (back.states.size() > 1) {
          const TimedTrajectory back_timing = time_parameterize(*kin_, back);
          std::vector<ExecutedFrame> more =
              execute_plan(*kin_, back, back_timing, clock_, &next_frame_t_, cfg_.executor, &odom_);
          for (ExecutedFrame& ef : more) ef.trajectory_index = frames.back().trajectory_index;
          clock_ += back_timing.execution_time_s;
          frames.insert(frames.end(), more.begin(), more.end());
        }
      }
      out.execution_time_s = clock_ - clock_before;
      break;
    }
  }
  const double path_before = path_m_;
  const PinholeCamera& K = camera();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const ExecutedFrame& ef = frames[i];
    path_m_ += (ef.config_true.head<2>() - current_.head<2>()).norm();
    current_ = ef.config_true;
    auto tic = Clock::now();
    const RenderOutput r = renderer_.render(K, ef.T_world_camera_true, robot_body_mesh(*kin_, ef.config_true), kRobotLabel);
    ms_render_ += std::chrono::duration<double, std::milli>(Clock::now() - tic).count();
    tic = Clock::now();
    SensorStats st;
    RobotFrame f;
    f.rgbd = apply_sensor_model(r, K, ef.twist, cfg_.sensor, frame_index_++, ef.t_s, &st);
    ms_sensor_ += std::chrono::duration<double, std::milli>(Clock::now() - tic).count();
    if (cfg_.self_filter && st.robot_pixels > 0) remove_robot_pixels(r, cfg_.self_filter_padding_px, &f.rgbd);
    f.rgbd.T_world_camera = ef.T_world_camera_true;  // the known start; the pose itself when localised
    f.rgbd.instance_labels = instance_labels_;
    f.T_world_camera_odom = ef.T_world_camera_odom;
    f.trajectory_index = ef.trajectory_index;
    truth_.push_back(truth_of(ef, st));
    ++out.frames;
    out.chassis_path_length_m = path_m_ - path_before;
    auto reply = on_frame(f);
    if (!reply) return reply.status();
    if (*reply == FrameReply::kStop && i + 1 < frames.size()) {
      // Stopped dead at this frame: what follows never happens, the odometry is replayed to here.
      out.stopped = true;
      if (i < planned_frames) {  // short of the contact: it does not happen
        out.contact.clear();
        out.contact_config.reset();
      }
      odom_ = odom_before;
      for (std::size_t j = 0; j <= i; ++j) odom_.update(frames[j].config_true.head<3>());
      clock_ = ef.t_s;
      next_frame_t_ = ef.t_s + 1.0 / cfg_.executor.frame_rate_hz;
      out.execution_time_s = clock_ - clock_before;
      break;
    }
  }
  return out;
}

}  // namespace opo
