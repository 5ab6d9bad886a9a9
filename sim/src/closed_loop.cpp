#include "opo/sim/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>

#include "opo/core/geometry.h"
#include "opo/core/log.h"
#include "opo/planning/distance_field.h"
#include "opo/planning/plan_metrics.h"
#include "opo/planning/timing.h"
#include "opo/sim/renderer.h"
#include "opo/sim/robot_body.h"

namespace opo {

bool box_inside_image(const PinholeCamera& K, const Eigen::Isometry3d& T_wc, const GravityBox& box) {
  const Eigen::Isometry3d T_cw = T_wc.inverse();
  for (const Eigen::Vector3d& c : box.corners()) {
    const Eigen::Vector3d p = T_cw * c;
    if (!(p.z() > 0.05)) return false;
    const double u = K.fx * p.x() / p.z() + K.cx, v = K.fy * p.y() / p.z() + K.cy;
    if (u < 0 || u > K.width || v < 0 || v > K.height) return false;
  }
  return true;
}

SimTrajectories sim_trajectories(const SimRun& run) {
  SimTrajectories tr;
  for (const auto& f : run.frames) {
    tr.t_s.push_back(f.t_s);
    tr.truth.push_back(f.T_world_camera_true);
    tr.used.push_back(f.T_world_camera_used);
    tr.odometry.push_back(f.T_world_camera_odom);
  }
  return tr;
}

namespace {

using Clock = std::chrono::steady_clock;

Trajectory trajectory_from_configs(const std::vector<RobotConfig>& configs) {
  Trajectory t;
  for (const RobotConfig& c : configs) t.states.push_back(make_state(c, RobotConfig::Zero()));
  return t;
}

class LoopRunner {
 public:
  LoopRunner(const Scene& scene, const SimConfig& cfg, const SimProgress& progress, const SimFrameSink& sink)
      : scene_(scene), cfg_(cfg), progress_(progress), sink_(sink),
        kin_(std::make_shared<Kinematics>(scene.robot)),
        odom_(scene.start, cfg.executor), landmarks_(cfg.mapping.landmarks) {
    renderer_.add_mesh(scene.room_mesh(), 0);
    for (std::size_t k = 0; k < scene.objects.size(); ++k)
      renderer_.add_mesh(scene.objects[k].mesh_world, static_cast<std::uint16_t>(k + 1));
    renderer_.commit();
    run_.scene = scene.name;
    run_.method = plan_method_name(cfg.method);
    run_.occupancy = std::make_shared<OccupancyMap>(cfg.mapping.occupancy);
    ObjectMapConfig oc = cfg.mapping.objects;
    oc.detections_only = false;
    object_cfg_ = oc;
    run_.objects = std::make_shared<ObjectMap>(oc);
    run_.true_poses = cfg.use_true_poses;
    tracker_ = std::make_unique<Tracker>(cfg.tracking);
    current_.head<3>() = scene.start;
    current_.tail<kNumJoints>() = scene.start_joints;
  }

  Result<SimRun> run() {
    const auto t0 = Clock::now();
    say("look-around at the start pose");
    {
      std::vector<RobotConfig> cs;
      for (int i = 0; i < cfg_.look_around_states; ++i) {
        RobotConfig c = current_;
        c[2] += cfg_.look_around_turn_rad * i / std::max(1, cfg_.look_around_states - 1);
        cs.push_back(c);
      }
      const Trajectory traj = trajectory_from_configs(cs);
      TimedTrajectory timing = time_parameterize(*kin_, traj);
      if (timing.execution_time_s < cfg_.look_around_min_duration_s && timing.execution_time_s > 0) {
        const double k = cfg_.look_around_min_duration_s / timing.execution_time_s;
        for (double& t : timing.t_s) t *= k;
        timing.execution_time_s = cfg_.look_around_min_duration_s;
      }
      if (Status s = execute(traj, timing, SimPhase::kLookAround, -1, nullptr); !s) return s;
      run_.look_around_time_s = timing.execution_time_s;
    }
    for (int round = 0; round < cfg_.max_targets; ++round) {
      // Clusters of every object seen twice (unconfirmed neighbours still shape the cluster);
      // a target needs one object seen min_observations_for_target times.
      const auto clusters = run_.objects->clusters(2);
      const ObjectCluster* best = nullptr;
      double best_d = 1e18;
      for (const auto& c : clusters) {
        if (explored(c.box) || !confirmed(c)) continue;
        const double d = (c.box.center.head<2>() - estimated_chassis().head<2>()).norm();
        if (d < best_d) {
          best_d = d;
          best = &c;
        }
      }
      if (log::level() == log::Level::kDebug) {
        std::ostringstream os;
        os << "map objects:";
        for (const auto& o : run_.objects->objects())
          os << " " << o.label << "#" << o.id << "@(" << o.box.center.x() << "," << o.box.center.y() << ")x" << o.n_observations;
        os << "; clusters:";
        for (const auto& c : clusters) {
          os << " {";
          for (int id : c.object_ids) os << id << " ";
          os << "}";
        }
        say(os.str());
      }
      if (!best) break;
      SimTargetRecord rec;
      rec.cluster_box = best->box;
      for (const auto& o : scene_.objects)
        if (inflated_contains(best->box, o.truth.center, cfg_.explored_margin_m)) rec.truth_ids.push_back(o.id);
      {
        std::ostringstream os;
        os << "round " << round + 1 << ": target cluster at (" << best->box.center.x() << ", " << best->box.center.y()
           << "), extent " << best->box.extent.x() << " x " << best->box.extent.y() << " x " << best->box.extent.z()
           << " m, " << best_d << " m away";
        say(os.str());
      }
      explored_.push_back(best->box);
      PlanRequest req;
      req.target = ObservationTarget::from_box(best->box);
      const Eigen::Vector3d start_est = estimated_chassis();
      req.start_pose = start_est;
      req.start_joints = JointVector(current_.tail<kNumJoints>());
      req.map = distance_field();
      auto plan = plan_observation(kin_, req, cfg_.planner, cfg_.method);
      // Open-loop execution from the true pose: the planned chassis path moved by the
      // estimate's error (identity with true poses).
      const Trajectory exec_traj = plan ? moved_to_truth(plan->trajectory, start_est) : Trajectory();
      if (!plan) {
        rec.status = plan.status().message();
        say("  planning failed: " + rec.status + "; the cluster is skipped");
        run_.targets.push_back(rec);
        continue;
      }
      rec.planned = true;
      rec.status = "ok";
      rec.planning_time_s = plan->planning_time_s;
      const TimedTrajectory timing = time_parameterize(*kin_, exec_traj);
      rec.execution_time_s = timing.execution_time_s;
      if (log::level() == log::Level::kDebug) {
        // The plan as the planner saw it (its map, its box, from the estimated start).
        const PlanMetrics pm = evaluate_plan(*kin_, plan->trajectory, time_parameterize(*kin_, plan->trajectory),
                                             req.target, req.map.get(), plan->planning_time_s);
        std::ostringstream os;
        os.precision(9);
        os << "  plan (box yaw " << best->box.yaw_rad << " rad, loop R " << plan->circle_radius_m
           << " m): completeness " << pm.completeness_rate << ", self-observation " << pm.self_observation_rate
           << ", collisions " << pm.collision_count << ", chassis path " << pm.chassis_path_length_m
           << " m; replay (with OUT/<method>/octomap.bt, the run's final map): opo plan --object \""
           << best->box.center.transpose() << " " << best->box.yaw_rad << " " << best->box.extent.transpose()
           << "\" --start \"" << start_est.transpose() << "\" --start-joints \""
           << current_.tail<kNumJoints>().transpose() << "\"";
        log::debug(os.str());
      }
      const double before = path_;
      const std::vector<GravityBox> truth = truth_boxes(rec.truth_ids);
      const std::size_t f0 = run_.frames.size();
      if (Status s = execute(exec_traj, timing, SimPhase::kObservation, round, &truth); !s) return s;
      rec.frames = static_cast<int>(run_.frames.size() - f0);
      rec.chassis_path_length_m = path_ - before;
      run_.planning_time_s += rec.planning_time_s;
      run_.execution_time_s += rec.execution_time_s;
      run_.chassis_path_length_m += rec.chassis_path_length_m;
      {
        std::ostringstream os;
        os << "  " << run_.method << " plan: " << plan->trajectory.size() << " states, planned in "
           << rec.planning_time_s << " s, executed " << rec.execution_time_s << " s (" << rec.frames
           << " frames), chassis path " << rec.chassis_path_length_m << " m";
        say(os.str());
      }
      run_.targets.push_back(rec);
    }
    run_.objects->finalize();
    run_.wall_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return std::move(run_);
  }

 private:
  // The chassis pose the robot believes: from the last mapped camera pose and the exact arm
  // joints (camera-to-base through the kinematic chain).
  Eigen::Vector3d estimated_chassis() const {
    if (cfg_.use_true_poses || !last_used_) return current_.head<3>();
    const Eigen::Isometry3d T_wb_true = se2_to_se3(current_.x(), current_.y(), current_.z());
    const Eigen::Isometry3d T_bc = T_wb_true.inverse() * kin_->camera_pose(current_);
    const Eigen::Isometry3d T_wb = *last_used_ * T_bc.inverse();
    const double yaw_true = current_.z();
    const double yaw = std::atan2(T_wb.linear()(1, 0), T_wb.linear()(0, 0));
    return Eigen::Vector3d(T_wb.translation().x(), T_wb.translation().y(), yaw_true + wrap_angle(yaw - yaw_true));
  }

  Trajectory moved_to_truth(Trajectory traj, const Eigen::Vector3d& start_est) const {
    const Eigen::Vector3d truth = current_.head<3>();
    const double dyaw = truth.z() - start_est.z();
    if ((truth - start_est).norm() < 1e-12) return traj;
    const Eigen::Rotation2Dd R(dyaw);
    for (StateVector& s : traj.states) {
      const Eigen::Vector2d p = R * (s.head<2>() - start_est.head<2>()) + truth.head<2>();
      const Eigen::Vector2d v = R * s.segment<2>(3);
      s.head<2>() = p;
      s[2] += dyaw;
      s.segment<2>(3) = v;
    }
    return traj;
  }

  void say(const std::string& s) const {
    if (progress_) progress_("[" + run_.method + "] " + s);
  }

  static bool inflated_contains(const GravityBox& b, const Eigen::Vector3d& p, double margin) {
    return b.signed_distance(Eigen::Vector3d(p.x(), p.y(), b.center.z())) < margin;
  }

  // An object whose box has stopped growing: over its last 10 observations the extent changed
  // by less than 2 cm (a model still growing has its centre where the views so far put it).
  static bool model_settled(const MapObject& o) {
    constexpr std::size_t kSpan = 10;
    constexpr double kSettled_m = 0.02;
    const auto& h = o.extent_history;
    return h.size() > kSpan && (h.back() - h[h.size() - 1 - kSpan]).norm() < kSettled_m;
  }

  bool confirmed(const ObjectCluster& c) const {
    for (const auto& o : run_.objects->objects())
      if (o.n_observations >= cfg_.min_observations_for_target &&
          std::find(c.object_ids.begin(), c.object_ids.end(), o.id) != c.object_ids.end())
        return true;
    return false;
  }

  bool explored(const GravityBox& box) const {
    for (const GravityBox& e : explored_)
      if (inflated_contains(e, box.center, cfg_.explored_margin_m) || inflated_contains(box, e.center, 0.0)) return true;
    return false;
  }

  std::vector<GravityBox> truth_boxes(const std::vector<std::string>& ids) const {
    std::vector<GravityBox> out;
    for (const auto& o : scene_.objects)
      if (std::find(ids.begin(), ids.end(), o.id) != ids.end()) out.push_back(o.truth);
    return out;
  }

  std::shared_ptr<const DistanceField> distance_field() const {
    std::vector<Eigen::Vector3d> occ;
    for (const Eigen::Vector3d& p : run_.occupancy->occupied_centers())
      if (p.z() > std::max(cfg_.planner.floor_clearance_m, cfg_.obstacle_min_height_m)) occ.push_back(p);
    if (occ.empty()) return nullptr;
    const Eigen::Vector3d lo(scene_.room_min.x() - 0.5, scene_.room_min.y() - 0.5, -0.2);
    const Eigen::Vector3d hi(scene_.room_max.x() + 0.5, scene_.room_max.y() + 0.5, scene_.wall_height_m + 0.3);
    return std::make_shared<DistanceField>(occ, lo, hi, 0.05);
  }

  Status execute(const Trajectory& traj, const TimedTrajectory& timing, SimPhase phase, int round,
                 const std::vector<GravityBox>* truth) {
    const std::vector<ExecutedFrame> frames =
        execute_plan(*kin_, traj, timing, clock_, &next_frame_t_, cfg_.executor, &odom_);
    clock_ += timing.execution_time_s;
    const PinholeCamera& K = scene_.robot.camera.intrinsics;
    for (const ExecutedFrame& ef : frames) {
      path_ += (ef.config_true.head<2>() - current_.head<2>()).norm();
      current_ = ef.config_true;
      auto tic = Clock::now();
      auto toc = [&tic]() {
        const auto now = Clock::now();
        const double ms = std::chrono::duration<double, std::milli>(now - tic).count();
        tic = now;
        return ms;
      };
      const RenderOutput r = renderer_.render(K, ef.T_world_camera_true, robot_body_mesh(*kin_, ef.config_true), kRobotLabel);
      run_.ms_render += toc();
      SensorStats st;
      RgbdFrame f = apply_sensor_model(r, K, ef.twist, cfg_.sensor, frame_index_++, ef.t_s, &st);
      run_.ms_sensor += toc();
      if (cfg_.self_filter && st.robot_pixels > 0) remove_robot_pixels(r, cfg_.self_filter_padding_px, &f);
      Eigen::Isometry3d T_used = ef.T_world_camera_true;
      bool fallback = false;
      TrackResult tr;
      if (!cfg_.use_true_poses) {
        // The robot knows its start pose: the tracker's world is the scene's.
        tr = tracker_->track(f, K, ef.T_world_camera_odom, ef.T_world_camera_true);
        T_used = tr.T_world_camera;
        fallback = !tr.ok();
        if (tr.status == TrackStatus::kOdometryOnly) ++run_.tracking_odometry_only;
        if (tr.status == TrackStatus::kTracked && tr.manhattan_normals > 0) ++run_.tracking_structural_yaw;
        if (tr.ok() && tr.wall_position_walls > 0) ++run_.tracking_wall_position;
        if (!fallback && cfg_.mapping.object_landmarks && st.robot_pixels == 0) {
          // Object landmarks: the unoccluded instance-mask boxes against the map objects'
          // ellipsoids (objects seen often enough), in the sliding window with the tracker's motion.
          std::map<int, Ellipsoid> good;
          for (const MapObject& o : run_.objects->objects())
            if (o.n_observations >= cfg_.mapping.landmark_min_observations && model_settled(o)) good[o.id] = o.ellipsoid;
          int used = 0;
          T_used = landmarks_.add_and_optimise(T_used, unoccluded_mask_boxes(f), good, K, &used);
          run_.landmark_boxes += used;
          tracker_->correct_last_pose(T_used);
        } else if (fallback || st.robot_pixels > 0) {
          landmarks_.reset();  // the window's motion chain is broken
        }
        if (fallback) {
          ++run_.tracking_fallbacks;
          if (run_.tracking_fallbacks <= 5) say("  tracking fell back at t = " + std::to_string(ef.t_s) + " s: " + tr.failure);
        }
      }
      run_.ms_tracking += toc();
      last_used_ = T_used;
      f.T_world_camera = T_used;
      if (!fallback) {
        // Mapping: OctoMap and objects (instance ids -> the scene's class labels).
        const PointCloud cloud = depth_to_cloud(f, K, cfg_.sensor.min_range_m, cfg_.sensor.max_range_m);
        run_.occupancy->insert(cloud, T_used);
        run_.ms_octomap += toc();
        for (FrameObject& fo : extract_frame_objects(f, K, T_used, object_cfg_)) {
          const int id = std::stoi(fo.label.substr(fo.label.find('_') + 1));
          fo.label = scene_.objects[static_cast<std::size_t>(id - 1)].label;
          run_.objects->integrate(fo, &f, &K, &T_used);
        }
        run_.ms_objects += toc();
      }
      SimFrameRecord rec;
      rec.t_s = ef.t_s;
      rec.phase = phase;
      rec.target_index = round;
      rec.config_true = ef.config_true;
      rec.T_world_camera_true = ef.T_world_camera_true;
      rec.T_world_camera_used = T_used;
      rec.T_world_camera_odom = ef.T_world_camera_odom;
      rec.tracking_fallback = fallback;
      if (!cfg_.use_true_poses) {
        rec.tracking_status = track_status_name(tr.status);
        rec.tracking_failure = tr.failure;
        rec.tracking_valid_points = tr.valid_points;
      }
      rec.sensor = st;
      for (const auto& o : scene_.objects) {
        const Eigen::Vector3d c(ef.config_true.x(), ef.config_true.y(), std::min(0.1, o.truth.center.z()));
        if (o.truth.signed_distance(c) < scene_.robot.chassis.footprint_radius_m) rec.collision = true;
      }
      {
        const KinematicState ks = kin_->compute(ef.config_true);
        rec.floor_contact = ks.T_world_camera.translation().z() < 0.0;
        for (std::size_t i = 0; i < scene_.robot.spheres.size(); ++i)
          rec.floor_contact = rec.floor_contact || sphere_through_floor(scene_.robot.spheres[i], ks.sphere_centers_world[i]);
      }
      if (truth && !truth->empty()) {
        rec.target_complete = true;
        for (const GravityBox& b : *truth) rec.target_complete = rec.target_complete && box_inside_image(K, ef.T_world_camera_true, b);
      }
      if (sink_) {
        if (Status s = sink_(f, rec); !s) return s;
      }
      run_.frames.push_back(rec);
      if (run_.frames.size() % 100 == 0) {
        std::ostringstream os;
        os << "  frame " << run_.frames.size() << " (t = " << ef.t_s << " s), " << run_.objects->objects().size()
           << " map objects";
        say(os.str());
      }
    }
    return Status::ok();
  }

  const Scene& scene_;
  SimConfig cfg_;
  SimProgress progress_;
  SimFrameSink sink_;
  std::shared_ptr<Kinematics> kin_;
  ChassisOdometry odom_;
  Renderer renderer_;
  ObjectMapConfig object_cfg_;
  SimRun run_;
  std::unique_ptr<Tracker> tracker_;
  LandmarkWindow landmarks_;
  std::optional<Eigen::Isometry3d> last_used_;  // last camera pose given to mapping
  RobotConfig current_ = RobotConfig::Zero();
  std::vector<GravityBox> explored_;
  double clock_ = 0.0, next_frame_t_ = 0.0, path_ = 0.0;
  std::uint64_t frame_index_ = 0;
};

}  // namespace

Result<SimRun> run_closed_loop(const Scene& scene, const SimConfig& config, const SimProgress& progress,
                               const SimFrameSink& sink) {
  if (scene.objects.empty()) return Status::invalid_argument("scene '" + scene.name + "' has no objects");
  if (!(config.executor.frame_rate_hz > 0)) return Status::invalid_argument("frame rate must be positive");
  LoopRunner runner(scene, config, progress, sink);
  return runner.run();
}

}  // namespace opo
