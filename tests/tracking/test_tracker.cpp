// Frame-to-model tracking: known motions in a rendered room (exact and with the Kinect noise
// model), the real TUM fr3/cabinet keyframes against motion capture, and failure handling
// (all-zero depth, a frame from another sequence) that must leave the model untouched.
#include "opo/tracking/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "opo/core/geometry.h"
#include "opo/datasets/tum.h"
#include "opo/eval/trajectory_metrics.h"
#include "opo/slam/recording.h"
#include "opo/sim/closed_loop.h"
#include "opo/sim/renderer.h"
#include "opo/sim/scene.h"
#include "opo/sim/scene_generator.h"
#include "opo/sim/sensor.h"
#include "support/presets.h"
#include "support/test_camera.h"
#include "support/record.h"
#include "support/rendered_room.h"

namespace opo {
namespace {
using test::kinect;
using test::look_at;

constexpr double kExactTransTol = 0.005;  // m, noise-free render, 12 cm motion
constexpr double kExactRotTol = 0.3;      // deg
constexpr double kNoisyTransTol = 0.015;  // m, Kinect noise model
constexpr double kNoisyRotTol = 0.6;      // deg
constexpr double kPriorTransTol = 0.025;  // m, after a 40 cm jump with a drifted odometry prior
constexpr double kPlanarExactTol = 1e-6;  // m / unit-vector difference: planar correction
constexpr double kTurnDriftTransTol = 0.001;  // m after a 12 s turn in place, exact odometry
constexpr double kTurnDriftRotTol = 0.1;       // deg
constexpr double kStructuralYawTol = 0.25;   // deg after a 12 s turn with odometry 2 deg off in yaw
constexpr double kDriftedYawMin = 1.0;       // deg: without the structural yaw the estimate keeps most of it
constexpr double kKalmanDriftShare = 0.25;   // of the drift left without: walls + Kalman against 10x the sim's drift
constexpr double kSidewaysDrift = 0.025;     // of the travel: the odometry's error in the drive
constexpr double kWallDriftShare = 0.25;     // of the position drift left without the walls' offsets
// ... of its rms over the drive, which includes the frames the filter takes to pull the estimate
// in: with a wall's measurement counted as 1/16 of its points (config/wheeled_robot.yaml), more.
constexpr double kWallDriftRmsShare = 0.3;
constexpr double kWallExactTol = 0.004;      // m: exact odometry (the ICP alone ends 4.7 mm off)
constexpr double kCabinetAteTol = 0.015;  // m, the tracking issue's bound on the real keyframes
constexpr double kMapIntactTol = 0.02;    // m, object box centre: corrupted vs clean run
constexpr double kSameTrackTol = 0.03;    // m, camera position: corrupted vs clean run

using test::Room;

Room& room() {
  static Room r;
  return r;
}

// A frame from another sequence: real cabinet keyframe 20 (a different room and camera), stamped t.
RgbdFrame alien_frame(double t) {
  auto ds = open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet");
  if (!ds) throw std::runtime_error(ds.status().message());
  auto f = load_tum_frame(*ds, 20);
  if (!f) throw std::runtime_error(f.status().message());
  RgbdFrame frame = *f;
  frame.timestamp_s = t;
  return frame;
}

double rot_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return rotation_angle_between(a.linear(), b.linear()) * 180.0 / M_PI;
}

// A camera 1 m above the floor moving along the room towards the desk and chair, turning left
// past them towards the room's corner.
std::vector<Eigen::Isometry3d> sweep(int n, double step_m, double step_rad) {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d eye(1.0 + step_m * i, 0.3, 1.0);
    const double a = 0.5 + step_rad * i;
    poses.push_back(look_at(eye, eye + Eigen::Vector3d(std::cos(a), std::sin(a), -0.35)));
  }
  return poses;
}

void run_sweep(bool noisy, double trans_tol, double rot_tol) {
  const auto poses = sweep(8, 0.12, 0.08);  // 12 cm and 4.6 deg per frame, no odometry
  if (std::getenv("OPO_DUMP_SWEEP")) {
    std::vector<RgbdFrame> fs;
    for (std::size_t i = 0; i < poses.size(); ++i) fs.push_back(room().frame(poses[i], 0.5 * i, noisy, static_cast<int>(i)));
    (void)write_tum_dataset(std::getenv("OPO_DUMP_SWEEP"), fs, kinect());
  }
  Tracker tracker;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const TrackResult r = tracker.track(room().frame(poses[i], 0.5 * i, noisy, static_cast<int>(i)), kinect(),
                                        std::nullopt, poses[0]);
    ASSERT_TRUE(r.ok()) << "frame " << i << ": " << r.failure;
    EXPECT_LT((r.T_world_camera.translation() - poses[i].translation()).norm(), trans_tol * std::max<double>(1, i)) << i;
    EXPECT_LT(rot_deg(r.T_world_camera, poses[i]), rot_tol * std::max<double>(1, i)) << i;
    if (i > 0) {
      EXPECT_GT(r.inlier_fraction, 0.5);
    }
  }
  EXPECT_EQ(tracker.fallbacks(), 0);
}

TEST(Tracker, RecoversKnownMotionsInARenderedRoom) { run_sweep(false, kExactTransTol, kExactRotTol); }

TEST(Tracker, RecoversKnownMotionsWithTheKinectNoiseModel) { run_sweep(true, kNoisyTransTol, kNoisyRotTol); }

TEST(Tracker, UsesTheOdometryPriorsMotion) {
  // The odometry says where the camera went (in its own, offset world frame): a 40 cm jump with
  // 15 deg of turn, too far for constant velocity, is tracked from the prior.
  const auto poses = sweep(2, 0.4, 0.26);
  const Eigen::Isometry3d odom_world = make_pose({5, -3, 0}, so3_exp({0, 0, 1.0}));
  Tracker tracker;
  ASSERT_TRUE(tracker.track(room().frame(poses[0], 0, true), kinect(), odom_world * poses[0], poses[0]).ok());
  const Eigen::Isometry3d drifted = odom_world * poses[1] * make_pose({0.03, 0, 0.02}, so3_exp({0, 0.02, 0}));
  const TrackResult r = tracker.track(room().frame(poses[1], 0.5, true, 1), kinect(), drifted);
  ASSERT_TRUE(r.ok()) << r.failure;
  // Better than the drifted odometry (3.6 cm off) in every direction the geometry constrains;
  // directions it leaves open keep the prediction.
  const double odom_err = (r.T_predicted.translation() - poses[1].translation()).norm();
  const double err = (r.T_world_camera.translation() - poses[1].translation()).norm();
  EXPECT_GT(odom_err, 0.03);
  EXPECT_LT(err, kPriorTransTol);
  EXPECT_LT(err, 0.6 * odom_err);
  EXPECT_LT(rot_deg(r.T_world_camera, poses[1]), kNoisyRotTol);
}

TEST(Tracker, PlanarCorrectionKeepsHeightRollAndPitchOfTheOdometry) {
  // The simulator's robot: odometry drifting in x, y and yaw only (a wheeled base on a flat
  // floor, exact arm encoders). The correction must stay planar, to rounding, and not lose to
  // the odometry. Drift faster than the simulator's: 1.5 mm, 1 mm and 0.03 deg per frame (about
  // the world origin, 2 m away) over 40 frames at 10 Hz while the camera creeps along the room.
  // (The preset trusts the odometry's increments - information capped at one point's - so it
  // corrects such a drift only slowly; see README "Tracking".)
  const auto poses = sweep(40, 0.005, 0.003);
  Tracker tracker(test::odometry_tracking());
  double odom_err = 0, err = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const double k = static_cast<double>(i);
    const Eigen::Isometry3d drift = make_pose({0.0015 * k, 0.001 * k, 0}, so3_exp({0, 0, 0.0005 * k}));
    const TrackResult r = tracker.track(room().frame(poses[i], 0.1 * i, true, static_cast<int>(i)), kinect(),
                                        drift * poses[i], poses[0]);
    ASSERT_TRUE(r.ok()) << i << ": " << r.failure;
    const Eigen::Isometry3d& T = r.T_world_camera;
    EXPECT_NEAR(T.translation().z(), poses[i].translation().z(), kPlanarExactTol) << i;
    // The camera's tilt (its axes against the vertical) is the truth's.
    EXPECT_LT((T.linear().transpose() * Eigen::Vector3d::UnitZ() - poses[i].linear().transpose() * Eigen::Vector3d::UnitZ()).norm(),
              kPlanarExactTol) << i;
    if (i + 1 == poses.size()) {
      err = (T.translation() - poses[i].translation()).norm();
      odom_err = ((drift * poses[i]).translation() - poses[i].translation()).norm();
    }
  }
  EXPECT_GT(odom_err, 0.04);
  EXPECT_LT(err, odom_err);
  test::record("summary", "planar correction: odometry %.4f m off, tracker %.4f m\n", odom_err, err);
}

// The look-around's camera path in the bedroom at yaw, with its twist.
std::pair<Eigen::Isometry3d, CameraTwist> turning_camera(double yaw, double w) {
  return test::turning_camera(room(), yaw, w);
}

TEST(Tracker, TurnInPlaceWithMotionBlurAndExactOdometryDoesNotDrift) {
  // The simulator's look-around: the chassis turns in place (camera 0.3 m off its centre, 1.1 m
  // up) at 0.21 rad/s through the bedroom, the sensor model's motion blur on, exact odometry.
  // With the static noise model the model crept and pulled the estimate 2.4 mm off in 12 s
  // (3.3 cm with a larger information cap); the preset's blur-aware noise keeps it put.
  const double w = 2 * M_PI / 30.0;
  Tracker tracker(test::odometry_tracking());
  Eigen::Isometry3d T, est;
  for (int i = 0; i < 120; ++i) {
    const auto [Ti, tw] = turning_camera(w * 0.1 * i, w);
    T = Ti;
    const TrackResult r = tracker.track(room().frame(T, 0.1 * i, true, i, tw), kinect(), T, T);
    ASSERT_TRUE(r.ok()) << i << ": " << r.failure;
    est = r.T_world_camera;
  }
  EXPECT_LT((est.translation() - T.translation()).norm(), kTurnDriftTransTol);
  EXPECT_LT(rot_deg(est, T), kTurnDriftRotTol);
}

// generated:16 (opo scene generate --seed 16): an L-shaped room turned 8.1 deg off the world's
// axes, the robot starting in a corner 2.9 m from two walls.
Room& off_axes_room() {
  static Room r([] {
    const std::string robot = std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml";
    auto yaml = generate_scene_yaml(16, SceneGeneratorConfig{}, OPO_DATASETS_DIR, robot);
    if (!yaml) throw std::runtime_error(yaml.status().message());
    auto s = parse_scene(*yaml, "generated:16", OPO_DATASETS_DIR);
    if (!s) throw std::runtime_error(s.status().message());
    return *s;
  }());
  return r;
}

struct LookAround {
  double worst_deg = 0, final_m = 0;
  int yaw_frames = 0, position_frames = 0;
};
LookAround look_around_off_axes(const TrackerConfig& cfg) {
  const double w = 2 * M_PI / 30.0, yaw0 = off_axes_room().scene.start.z();
  Tracker tracker(cfg);
  LookAround out;
  Eigen::Isometry3d T, est;
  for (int i = 0; i < 120; ++i) {  // the first 12 s: two walls, then a short piece leaving the view
    const auto [Ti, tw] = test::turning_camera(off_axes_room(), yaw0 + w * 0.1 * i, w);
    T = Ti;
    const TrackResult r = tracker.track(off_axes_room().frame(T, 0.1 * i, true, i, tw), kinect(), T, T);
    EXPECT_TRUE(r.ok()) << i << ": " << r.failure;
    est = r.T_world_camera;
    out.worst_deg = std::max(out.worst_deg, rot_deg(est, T));
  }
  out.final_m = (est.translation() - T.translation()).norm();
  out.yaw_frames = tracker.manhattan_frames();
  out.position_frames = tracker.wall_position_frames();
  return out;
}

TEST(Tracker, StructuralReferencesHoldAnExactOdometryInARoomOffTheAxes) {
  // The look-around in the corner of a room off the world's axes, exact odometry: the structural
  // references must not pull the estimate away from it. A short piece of wall seen obliquely
  // fitted its direction up to a degree off (the depth noise along the rays turned the line);
  // the axes set from such a piece, or a yaw measured on one, pulled the estimate after it.
  const LookAround off = look_around_off_axes(test::odometry_tracking());
  const LookAround on = look_around_off_axes(test::sim_preset().slam.tracking);
  test::record("summary", "look-around in generated:16, exact odometry: worst rotation error / final position error "
               "without the structural references %.3f deg / %.4f m, with %.3f deg / %.4f m (%d frames measured by "
               "the walls' directions, %d by their offsets)\n", off.worst_deg, off.final_m, on.worst_deg, on.final_m,
               on.yaw_frames, on.position_frames);
  EXPECT_GT(on.yaw_frames, 40);
  EXPECT_LT(on.worst_deg, std::max(off.worst_deg, kTurnDriftRotTol));
  EXPECT_LT(on.final_m, kWallExactTol);
}

// The look-around's turn with odometry whose yaw creeps 0.017 deg per frame about the chassis'
// centre (2 deg after 12 s; the simulator's odometry drifts about 1 deg per minute): returns the
// final yaw error (deg) and the frames the structural yaw measured.
struct TurnResult {
  double final_deg = 0, rms_deg = 0;
  int frames_measured = 0;
};
TurnResult turn_with_yaw_drift(const TrackerConfig& cfg) {
  const double w = 2 * M_PI / 30.0, drift_per_frame = 0.0003;
  Tracker tracker(cfg);
  double sq = 0.0;
  const Eigen::Vector2d c0 = room().scene.start.head<2>();
  Eigen::Isometry3d T, est;
  for (int i = 0; i < 120; ++i) {
    const auto [Ti, tw] = turning_camera(w * 0.1 * i, w);
    T = Ti;
    const Eigen::Vector3d centre(c0.x(), c0.y(), 0.0);
    const Eigen::Matrix3d Rd = so3_exp({0, 0, drift_per_frame * i});
    const Eigen::Isometry3d drift = make_pose(centre - Rd * centre, Rd);
    const TrackResult r = tracker.track(room().frame(T, 0.1 * i, true, i, tw), kinect(), drift * T, T);
    EXPECT_TRUE(r.ok()) << i << ": " << r.failure;
    est = r.T_world_camera;
    sq += rot_deg(est, T) * rot_deg(est, T);
  }
  return {rot_deg(est, T), std::sqrt(sq / 120.0), tracker.manhattan_frames()};
}
// The preset with the structural yaw: fixed sigma and every plane, or the simulator's own
// setting (walls only, Kalman-weighted).
TrackerConfig structural(bool on, bool walls_kalman) {
  if (walls_kalman) return test::sim_preset().slam.tracking;
  TrackerConfig cfg = test::odometry_tracking();
  cfg.manhattan_sigma_rad = on ? 0.005 : 0.0;
  return cfg;
}

TEST(Tracker, WallsOnlyStructuralYawDoesNotTakeAFaceWithFloorBeyondIt) {
  // The SUV in its large hall, its rear seen from 3 m with the floor beyond it on both sides and
  // the hall's walls out of view: its flat rear is a plane on the axes, but no wall.
  const Room suv(std::string(OPO_DATASETS_DIR) + "/scenes/suv.yaml");
  auto frames_measured = [&](bool walls_only) {
    TrackerConfig cfg = test::odometry_tracking();
    cfg.manhattan_sigma_rad = 0.005;
    cfg.manhattan_walls_only = walls_only;
    Tracker tracker(cfg);
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d eye(0.1 + 0.02 * i, -5.5, 1.1);
      const double a = M_PI / 2 + 0.01 * (i - 10);
      const Eigen::Isometry3d T = look_at(eye, eye + Eigen::Vector3d(std::cos(a), std::sin(a), -0.3));
      const RgbdFrame f = apply_sensor_model(suv.renderer.render(kinect(), T), kinect(), CameraTwist{}, SensorModelConfig{},
                                             static_cast<std::uint64_t>(i), 0.1 * i);
      EXPECT_TRUE(tracker.track(f, kinect(), T, T).ok()) << i;
    }
    return tracker.manhattan_frames();
  };
  const int all_frames = frames_measured(false), walls_frames = frames_measured(true);
  test::record("summary", "SUV rear from 3 m: %d frames measured with every plane, %d with walls only\n", all_frames, walls_frames);
  EXPECT_GT(all_frames, 10);
  EXPECT_EQ(walls_frames, 0);
}

TEST(Tracker, StructuralYawRemovesTheOdometrysYawDrift) {
  // The bedroom's walls and furniture share the room's axes. Without the structural yaw the
  // preset follows the odometry's increments (information capped at one point's) and keeps most
  // of the drift; with it the walls' directions, measured in the first frame, hold the yaw.
  const TurnResult off = turn_with_yaw_drift(structural(false, false));
  const TurnResult all = turn_with_yaw_drift(structural(true, false));
  const TurnResult walls = turn_with_yaw_drift(structural(true, true));
  test::record("summary", "turn with 2 deg of yaw drift, final / rms deg (frames measured): off %.3f / %.3f, every plane %.3f / %.3f (%d), walls + Kalman %.3f / %.3f (%d)\n",
              off.final_deg, off.rms_deg, all.final_deg, all.rms_deg, all.frames_measured, walls.final_deg, walls.rms_deg, walls.frames_measured);
  EXPECT_EQ(off.frames_measured, 0);
  EXPECT_GT(off.final_deg, kDriftedYawMin);
  EXPECT_GT(all.frames_measured, 60);
  EXPECT_LT(all.final_deg, kStructuralYawTol);
  // The simulator's setting (walls only, Kalman gain with 4e-4 rad of yaw noise per frame) is
  // tuned for its odometry's ~0.02 deg per frame of random drift; against this steady 0.017 deg
  // per frame the gain lags, and the last wall leaving the view (a short piece, a poor
  // measurement) is not trusted: measured 0.34 deg final, 0.12 deg rms.
  EXPECT_GT(walls.frames_measured, 60);
  EXPECT_LT(walls.final_deg, kKalmanDriftShare * off.final_deg);
  EXPECT_LT(walls.rms_deg, kKalmanDriftShare * off.rms_deg);
}

// The camera (1.1 m up, as in the look-around) driving 3 m across the bedroom at 0.375 m/s
// towards its corner at x = 5.5, y = -4.5 m, facing it (both walls in view throughout), with
// odometry creeping sideways by drift_share of the travel (the simulator's odometry: 2 % of the
// chassis' travel as noise): the final and rms position errors and the frames the walls' offsets
// corrected.
struct PositionResult {
  double final_m = 0, rms_m = 0;
  int frames_corrected = 0;
};
PositionResult drive_with_position_drift(const TrackerConfig& cfg, double drift_share) {
  const Eigen::Vector3d start(1.0, 0.2, 1.1), corner(5.5, -4.5, 0.6), dir(0.8, -0.6, 0.0), side(0.6, 0.8, 0.0);
  constexpr double kStep = 0.0375;  // m per frame at 10 Hz
  constexpr int kFrames = 80;
  Tracker tracker(cfg);
  double sq = 0.0;
  Eigen::Isometry3d T, est;
  for (int i = 0; i < kFrames; ++i) {
    const Eigen::Vector3d eye = start + kStep * i * dir;
    T = look_at(eye, corner);
    CameraTwist tw;
    tw.linear_mps = T.linear().transpose() * (10.0 * kStep * dir);
    const Eigen::Isometry3d drift = make_pose(drift_share * kStep * i * side, Eigen::Matrix3d::Identity());
    RgbdFrame f = apply_sensor_model(room().renderer.render(kinect(), T), kinect(), tw, SensorModelConfig{},
                                     static_cast<std::uint64_t>(i), 0.1 * i);
    const TrackResult r = tracker.track(f, kinect(), drift * T, T);
    EXPECT_TRUE(r.ok()) << i << ": " << r.failure;
    est = r.T_world_camera;
    const double e = (est.translation() - T.translation()).norm();
    sq += e * e;
  }
  return {(est.translation() - T.translation()).norm(), std::sqrt(sq / kFrames), tracker.wall_position_frames()};
}

TEST(Tracker, WallOffsetsRemoveTheOdometrysPositionDrift) {
  // The bedroom's walls are stored in the first frames at the known start pose; later frames'
  // offsets against them measure the prediction's x, y error. Without them the preset follows
  // the odometry's increments (information capped at one point's) and keeps most of the drift.
  TrackerConfig off = test::sim_preset().slam.tracking;
  off.wall_position = false;
  const TrackerConfig on = test::sim_preset().slam.tracking;
  const PositionResult drift_off = drive_with_position_drift(off, kSidewaysDrift);
  const PositionResult drift_on = drive_with_position_drift(on, kSidewaysDrift);
  const PositionResult exact_on = drive_with_position_drift(on, 0.0);
  test::record("summary", "3 m drive with 7.5 cm of sideways drift, final / rms m (frames corrected): off %.4f / %.4f, walls' offsets %.4f / %.4f (%d); exact odometry with them %.4f / %.4f\n",
              drift_off.final_m, drift_off.rms_m, drift_on.final_m, drift_on.rms_m, drift_on.frames_corrected,
              exact_on.final_m, exact_on.rms_m);
  EXPECT_EQ(drift_off.frames_corrected, 0);
  EXPECT_GT(drift_on.frames_corrected, 60);
  EXPECT_LT(drift_on.final_m, kWallDriftShare * drift_off.final_m);
  EXPECT_LT(drift_on.rms_m, kWallDriftRmsShare * drift_off.rms_m);
  // Exact odometry: the measured offsets carry no bias that would pull the estimate away
  // (measured 0.0027 / 0.0026 m; the ICP alone, walls off, 0.0047 / 0.0023 m).
  EXPECT_LT(exact_on.final_m, kWallExactTol);
  EXPECT_LT(exact_on.rms_m, kWallExactTol);
}

// Turns 40 frames one way with exact odometry (the model is built), then back with odometry
// drifting 0.75 mm per frame sideways; returns the final position error.
constexpr int kOut = 40;
constexpr double kDriftPerFrame = 0.00075;
struct DriftBack {
  double error_m = 0.0;
  std::size_t model_growth = 0;  // surfels added on the way back
};
DriftBack drift_back(const TrackerConfig& cfg) {
  constexpr double drift_per_frame = kDriftPerFrame;
  const double w = 2 * M_PI / 30.0;
  Tracker tracker(cfg);
  std::size_t built = 0;
  Eigen::Isometry3d est, T;
  for (int i = 0; i < 2 * kOut; ++i) {
    const double yaw = i < kOut ? w * 0.1 * i : w * 0.1 * (2 * kOut - 1 - i);
    const auto [Ti, tw] = turning_camera(yaw, i < kOut ? w : -w);
    T = Ti;
    const Eigen::Isometry3d drift = make_pose({0.0, drift_per_frame * std::max(0, i - kOut + 1), 0.0}, Eigen::Matrix3d::Identity());
    RgbdFrame f = apply_sensor_model(room().renderer.render(kinect(), T), kinect(), tw, SensorModelConfig{},
                                     static_cast<std::uint64_t>(i), 0.1 * i);
    const TrackResult r = tracker.track(f, kinect(), drift * T, T);
    EXPECT_TRUE(r.ok()) << i << ": " << r.failure;
    est = r.T_world_camera;
    if (i == kOut - 1) built = tracker.model_size();
  }
  return {(est.translation() - T.translation()).norm(), tracker.model_size() - built};
}

TEST(Tracker, AModelledSurfaceSeenAgainIsNotThickened) {
  // Back over ground the model has, with a drifting odometry: a point near a frozen surfel of the
  // same orientation adds no surfel (mature_guard_m), where noisy and drifted views otherwise
  // stack new surfels in front of and behind the modelled surfaces, which the rendering then mixes
  // in. (In the simulator this halved ours' ATE in the bedroom; the 40 frames here are too few
  // for the capped ICP to move the pose, see kSameError_m.)
  TrackerConfig guarded = test::odometry_tracking();
  TrackerConfig unguarded = guarded;
  unguarded.mature_guard_m = 0.0;
  const DriftBack with_guard = drift_back(guarded);
  const DriftBack without = drift_back(unguarded);
  test::record("summary", "drift back: %.4f m / %zu new surfels with the guard, %.4f m / %zu without\n", with_guard.error_m,
              with_guard.model_growth, without.error_m, without.model_growth);
  // Measured: 10725 against 13842 (and 13184 without the guard even with exact odometry: the
  // sensor noise alone thickens the surfaces).
  constexpr double kGuardedGrowthShare = 0.85;
  EXPECT_LT(double(with_guard.model_growth), kGuardedGrowthShare * double(without.model_growth));
  constexpr double kSameError_m = 0.001;  // over 40 frames the ICP's small gain barely moves either
  EXPECT_LT(with_guard.error_m, without.error_m + kSameError_m);
}

TEST(Tracker, NewGroundWithOdometryIsMappedAtTheOdometryPose) {
  // The camera turns to a side the model has never seen: too little overlap for the ICP, but the
  // frame does not contradict the model, so with odometry it is fused at the odometry's pose
  // and the next frame there tracks against it. A frame of another sequence still falls back.
  const Eigen::Vector3d eye(2.0, 0.3, 1.0);
  const Eigen::Isometry3d a = look_at(eye, eye + Eigen::Vector3d(1, 0, -0.35));
  const Eigen::Isometry3d b = look_at(eye, eye + Eigen::Vector3d(-1, 0.1, -0.35));
  const Eigen::Isometry3d b2 = look_at(eye + Eigen::Vector3d(-0.03, 0, 0), eye + Eigen::Vector3d(-1, 0.12, -0.35));
  Tracker tracker(test::odometry_tracking());
  ASSERT_TRUE(tracker.track(room().frame(a, 0.0, true), kinect(), a, a).ok());
  const std::size_t model = tracker.model_size();
  TrackResult r = tracker.track(room().frame(b, 0.1, true, 1), kinect(), b);
  EXPECT_EQ(r.status, TrackStatus::kOdometryOnly) << track_status_name(r.status) << ": " << r.failure;
  EXPECT_TRUE(r.ok());
  EXPECT_GT(tracker.model_size(), model);
  EXPECT_EQ(tracker.odometry_only(), 1);
  EXPECT_EQ(tracker.fallbacks(), 0);
  r = tracker.track(room().frame(b2, 0.2, true, 2), kinect(), b2);
  EXPECT_EQ(r.status, TrackStatus::kTracked) << r.failure;

  const std::size_t before = tracker.model_size();
  r = tracker.track(alien_frame(0.3), kinect(), b2);
  EXPECT_EQ(r.status, TrackStatus::kFallback) << track_status_name(r.status);
  EXPECT_EQ(tracker.model_size(), before);
}

// With odometry, a frame with nothing in range to register against is left to the odometry:
// placed at the odometry's motion from the last pose, counted as odometry-only, not lost.
TEST(Tracker, WithOdometryAFrameWithoutDepthKeepsTheOdometrysPose) {
  const auto poses = sweep(4, 0.1, 0.05);
  const Eigen::Isometry3d odom_world = make_pose({1, 2, 0}, so3_exp({0, 0, 0.4}));
  Tracker tracker;
  ASSERT_TRUE(tracker.track(room().frame(poses[0], 0.0, true), kinect(), odom_world * poses[0], poses[0]).ok());
  const TrackResult r1 = tracker.track(room().frame(poses[1], 0.5, true, 1), kinect(), odom_world * poses[1]);
  ASSERT_TRUE(r1.ok());
  const std::size_t model = tracker.model_size();
  RgbdFrame zero = room().frame(poses[2], 1.0, true, 2);
  std::fill(zero.depth.depth_m.begin(), zero.depth.depth_m.end(), 0.0f);
  const TrackResult r = tracker.track(zero, kinect(), odom_world * poses[2]);
  EXPECT_EQ(r.status, TrackStatus::kOdometryOnly) << r.failure;
  EXPECT_EQ(r.failure_kind, TrackFailure::kTooFewPoints);
  // The last estimate moved by the odometry's increment (odometry = odom_world * true pose).
  const Eigen::Isometry3d expected = r1.T_world_camera * poses[1].inverse() * poses[2];
  constexpr double kPoseTol = 1e-9;
  EXPECT_LT((r.T_world_camera.translation() - expected.translation()).norm(), kPoseTol);
  EXPECT_LT((r.T_world_camera.linear() - expected.linear()).norm(), kPoseTol);
  EXPECT_EQ(tracker.model_size(), model);  // no depth, nothing fused
  EXPECT_EQ(tracker.fallbacks(), 0);
  EXPECT_EQ(tracker.odometry_only(), 1);
}

TEST(Tracker, CorruptedFramesFallBackAndLeaveTheModelIntact) {
  const auto poses = sweep(4, 0.1, 0.05);
  Tracker tracker;
  ASSERT_TRUE(tracker.track(room().frame(poses[0], 0.0, true), kinect(), std::nullopt, poses[0]).ok());
  ASSERT_TRUE(tracker.track(room().frame(poses[1], 0.5, true, 1), kinect()).ok());
  const std::size_t model = tracker.model_size();

  // All-zero depth.
  RgbdFrame zero = room().frame(poses[2], 1.0, true, 2);
  std::fill(zero.depth.depth_m.begin(), zero.depth.depth_m.end(), 0.0f);
  TrackResult r = tracker.track(zero, kinect());
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.failure.find("valid depth"), std::string::npos) << r.failure;
  EXPECT_EQ(r.failure_kind, TrackFailure::kTooFewPoints);
  EXPECT_EQ(tracker.model_size(), model);

  // A frame from another sequence.
  r = tracker.track(alien_frame(1.5), kinect());
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.failure_kind, TrackFailure::kNone) << r.failure;
  EXPECT_NE(r.failure_kind, TrackFailure::kTooFewPoints) << r.failure;  // a full frame: an ICP test failed
  EXPECT_EQ(tracker.model_size(), model);
  EXPECT_EQ(tracker.fallbacks(), 2);

  // Tracking resumes on the next good frame (the prediction stays near the last good pose).
  r = tracker.track(room().frame(poses[2], 2.0, true, 3), kinect());
  EXPECT_TRUE(r.ok()) << r.failure;
  EXPECT_EQ(r.failure_kind, TrackFailure::kNone);
  EXPECT_LT((r.T_world_camera.translation() - poses[2].translation()).norm(), kNoisyTransTol);
}

TEST(Tracker, OfflineMappingCountsFallbacksAndKeepsThemOutOfTheMap) {
  // The first 14 real keyframes, once clean and once with keyframe 5's depth zeroed and keyframe 9
  // replaced by a rendered bedroom frame: both corrupted frames fall back, are counted, and the
  // object map and the tracked trajectory stay what the clean run gives.
  auto ds = open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet");
  ASSERT_TRUE(ds.is_ok());
  std::vector<RgbdFrame> clean, corrupted;
  for (std::size_t i = 0; i < 14; ++i) {
    auto f = load_tum_frame(*ds, i);
    ASSERT_TRUE(f.is_ok());
    clean.push_back(*f);
    corrupted.push_back(*f);
  }
  std::fill(corrupted[5].depth.depth_m.begin(), corrupted[5].depth.depth_m.end(), 0.0f);
  RgbdFrame alien = room().frame(sweep(1, 0, 0)[0], 0, true);
  alien.timestamp_s = corrupted[9].timestamp_s;
  alien.T_world_camera = corrupted[9].T_world_camera;
  alien.instance_mask.clear();
  corrupted[9] = alien;
  const std::string root = ::testing::TempDir() + "/opo_tracker_corrupt";
  ASSERT_TRUE(write_tum_dataset(root + "/clean", clean, ds->intrinsics).is_ok());
  ASSERT_TRUE(write_tum_dataset(root + "/corrupted", corrupted, ds->intrinsics).is_ok());
  auto a = open_tum_dataset(root + "/clean");
  auto b = open_tum_dataset(root + "/corrupted");
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  auto ra = map_recording(*a, ObjectSlamConfig());
  auto rb = map_recording(*b, ObjectSlamConfig());
  ASSERT_TRUE(ra.is_ok() && rb.is_ok());
  EXPECT_EQ(ra->slam->counters().fallbacks, 0);
  EXPECT_EQ(rb->slam->counters().fallbacks, 2);
  EXPECT_EQ(rb->slam->counters().mapped, 12);
  EXPECT_FALSE(rb->tracking[5].ok());
  EXPECT_FALSE(rb->tracking[9].ok());
  EXPECT_EQ(rb->slam->trajectory().size(), 14u);  // every frame has a pose; the two fallbacks are not mapped
  const auto& oa = ra->slam->objects().objects();
  const auto& ob = rb->slam->objects().objects();
  ASSERT_EQ(oa.size(), ob.size());
  for (std::size_t k = 0; k < oa.size(); ++k) EXPECT_LT((oa[k].box.center - ob[k].box.center).norm(), kMapIntactTol);
  // The frames after the corruption are tracked as in the clean run (whose model has two frames
  // more, hence a tolerance).
  for (std::size_t i = 10; i < 14; ++i) {
    EXPECT_TRUE(rb->tracking[i].ok()) << i;
    EXPECT_LT((ra->slam->trajectory()[i].translation() - rb->slam->trajectory()[i].translation()).norm(), kSameTrackTol) << i;
  }
}

// The real TUM fr3/cabinet keyframes (about 0.7 s apart, no odometry) tracked from the first
// motion-capture pose: the ATE against the rest.
double cabinet_ate(const TrackerConfig& cfg) {
  auto ds = open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet");
  if (!ds) throw std::runtime_error(ds.status().message());
  Tracker tracker(cfg);
  std::vector<double> t, gt_t;
  std::vector<Eigen::Isometry3d> est, gt;
  for (std::size_t i = 0; i < ds->frames.size(); ++i) {
    auto f = load_tum_frame(*ds, i);
    if (!f) throw std::runtime_error(f.status().message());
    const TrackResult r = tracker.track(*f, ds->intrinsics, std::nullopt, *ds->frames.front().T_world_camera);
    EXPECT_TRUE(r.ok()) << "keyframe " << i << ": " << r.failure;
    t.push_back(f->timestamp_s);
    est.push_back(r.T_world_camera);
    gt_t.push_back(f->timestamp_s);
    gt.push_back(*ds->frames[i].T_world_camera);
  }
  auto ate = absolute_trajectory_error(gt_t, gt, t, est);
  if (!ate) throw std::runtime_error(ate.status().message());
  EXPECT_EQ(ate->pairs, static_cast<int>(ds->frames.size()));
  return ate->rmse_m;
}

TEST(Tracker, TracksTheRealCabinetKeyframesWithinTheIssuesBound) {
  // The recordings' preset (the defaults), and without its photometric term: the cabinet's faces
  // are planes a point-to-plane ICP slides along, its texture pins them.
  TrackerConfig geometric;
  geometric.photometric_weight = 0.0;
  const double with_texture = cabinet_ate(TrackerConfig()), planes_only = cabinet_ate(geometric);
  test::record("summary", "cabinet keyframes ATE: %.4f m, without the photometric term %.4f m\n", with_texture, planes_only);
  EXPECT_LT(with_texture, kCabinetAteTol);
  EXPECT_GT(planes_only, with_texture);
}

}  // namespace
}  // namespace opo

