// Per-frame camera tracking on 640x480 frames (issue 6 target: tracking + mapping >= 15 frames/s
// on one core):
//  - BM_Track_CabinetKeyframes: the real TUM fr3/cabinet keyframes (0.7 s apart, no odometry:
//    large motions, constant-velocity prediction), each frame tracked against the model of the
//    frames before it;
//  - BM_Track_SimOdometry: rendered bedroom frames at 10 Hz along a slow chassis turn with an
//    odometry prior (the simulator's case);
//  - BM_TrackAndMap_*: the same plus the mapping step (OctoMap + objects) with the tracked pose.
// The sequences restart (fresh tracker and maps, paused) when exhausted, so the model size stays
// that of a real run. Run: taskset -c 0 build/bin/bench_tracking
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "opo/core/geometry.h"
#include "opo/datasets/tum.h"
#include "opo/mapping/object_map.h"
#include "opo/mapping/occupancy_map.h"
#include "opo/sim/closed_loop.h"
#include "opo/slam/object_slam.h"
#include "opo/tracking/tracker.h"
#include "opo/sim/renderer.h"
#include "opo/sim/scene.h"
#include "opo/sim/sensor.h"

namespace {

struct Sequence {
  opo::PinholeCamera K;
  std::vector<opo::RgbdFrame> frames;
  std::vector<std::optional<Eigen::Isometry3d>> odometry;
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  bool detections = false;
  std::vector<Eigen::Isometry3d> truth;
};

const Sequence& cabinet() {
  static const Sequence s = [] {
    Sequence out;
    const opo::TumDataset ds = opo::open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet").value();
    out.K = ds.intrinsics;
    out.start = *ds.frames.front().T_world_camera;
    out.detections = true;
    for (std::size_t i = 0; i < ds.frames.size(); ++i) {
      out.frames.push_back(opo::load_tum_frame(ds, i).value());
      out.truth.push_back(*out.frames.back().T_world_camera);
      out.odometry.push_back(std::nullopt);
    }
    return out;
  }();
  return s;
}

const Sequence& sim_turn() {
  static const Sequence s = [] {
    Sequence out;
    const opo::Scene scene = opo::load_scene(std::string(OPO_DATASETS_DIR) + "/scenes/bedroom.yaml").value();
    opo::Renderer r;
    r.add_mesh(scene.room_mesh(), 0);
    for (std::size_t k = 0; k < scene.objects.size(); ++k)
      r.add_mesh(scene.objects[k].mesh_world, static_cast<std::uint16_t>(k + 1));
    r.commit();
    out.K.fx = out.K.fy = 525.0;
    out.K.cx = 319.5;
    out.K.cy = 239.5;
    // 15 s of a 0.2 rad/s turn in place at 10 Hz, camera 1 m up and pitched 17 deg down, odometry with a small drift.
    const Eigen::Isometry3d odom_offset = opo::make_pose({0.02, -0.01, 0}, opo::so3_exp({0, 0, 0.01}));
    for (int i = 0; i < 150; ++i) {
      const double yaw = 0.02 * i;
      Eigen::Matrix3d R;
      R << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // level camera looking along +x
      const Eigen::Isometry3d T = opo::make_pose({1.6, -0.2, 1.0}, opo::so3_exp({0, 0, yaw}) * R * opo::so3_exp({-0.3, 0, 0}));
      opo::SensorModelConfig sc;
      opo::RgbdFrame f = opo::apply_sensor_model(r.render(out.K, T), out.K, opo::CameraTwist{}, sc, i, 0.1 * i);
      f.timestamp_s = 0.1 * i;
      out.frames.push_back(f);
      out.odometry.push_back(odom_offset * T * opo::make_pose({0.002 * (i % 3), 0, 0}, Eigen::Matrix3d::Identity()));
      out.truth.push_back(T);
      if (i == 0) out.start = T;
    }
    return out;
  }();
  return s;
}

void run(benchmark::State& state, const Sequence& seq, bool map) {
  // With odometry: the simulator's tracking preset without its structural references.
  opo::TrackerConfig tc;
  if (seq.odometry.front()) {
    opo::SimConfig sim;
    if (!opo::load_config_file(std::string(OPO_SOURCE_DIR) + "/config/wheeled_robot.yaml", &sim)) std::abort();
    tc = sim.slam.tracking;
    tc.manhattan_sigma_rad = 0.0;
    tc.wall_position = false;
  }
  auto tracker = std::make_unique<opo::Tracker>(tc);
  double err_sum = 0;
  opo::OccupancyMapConfig occ_cfg;
  occ_cfg.pixel_stride = 4;
  occ_cfg.max_range_m = 5.0;
  opo::ObjectMapConfig obj_cfg;
  obj_cfg.detections_only = seq.detections;
  auto occ = std::make_unique<opo::OccupancyMap>(occ_cfg);
  auto objects = std::make_unique<opo::ObjectMap>(obj_cfg);
  std::size_t k = 0;
  int fallbacks = 0;
  for (auto _ : state) {
    const std::size_t i = k++ % seq.frames.size();
    if (i == 0 && k > 1) {
      state.PauseTiming();
      tracker = std::make_unique<opo::Tracker>(tc);
      occ = std::make_unique<opo::OccupancyMap>(occ_cfg);
      objects = std::make_unique<opo::ObjectMap>(obj_cfg);
      state.ResumeTiming();
    }
    const opo::TrackResult r = tracker->track(seq.frames[i], seq.K, seq.odometry[i], seq.start);
    fallbacks += !r.ok();
    if (seq.truth.size() == seq.frames.size()) err_sum += (r.T_world_camera.translation() - seq.truth[i].translation()).norm();
    if (map && r.ok()) {
      const Eigen::Isometry3d& T = r.T_world_camera;
      occ->insert(opo::depth_to_cloud(seq.frames[i], seq.K, 0.3, 5.0), T);
      for (const auto& fo : opo::extract_frame_objects(seq.frames[i], seq.K, T, obj_cfg))
        objects->integrate(fo, &seq.frames[i], &seq.K, &T);
    }
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["fallbacks"] = fallbacks;
  if (!seq.truth.empty()) state.counters["mean_err_mm"] = 1000 * err_sum / double(state.iterations());
}

void BM_Track_CabinetKeyframes(benchmark::State& s) { run(s, cabinet(), false); }
void BM_Track_SimOdometry(benchmark::State& s) { run(s, sim_turn(), false); }
void BM_TrackAndMap_CabinetKeyframes(benchmark::State& s) { run(s, cabinet(), true); }
void BM_TrackAndMap_SimOdometry(benchmark::State& s) { run(s, sim_turn(), true); }
BENCHMARK(BM_Track_CabinetKeyframes)->Unit(benchmark::kMillisecond)->MinTime(5.0);
BENCHMARK(BM_Track_SimOdometry)->Unit(benchmark::kMillisecond)->MinTime(5.0);
BENCHMARK(BM_TrackAndMap_CabinetKeyframes)->Unit(benchmark::kMillisecond)->MinTime(5.0);
BENCHMARK(BM_TrackAndMap_SimOdometry)->Unit(benchmark::kMillisecond)->MinTime(5.0);

}  // namespace
