#include "opo/slam/recording.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "opo/apps/cli.h"
#include "opo/core/geometry.h"
#include "opo/core/json.h"
#include "opo/planning/distance_field.h"
#include "opo/sim/closed_loop.h"
#include "support/record.h"
#include "support/rendered_room.h"

namespace opo {
namespace {

namespace fs = std::filesystem;
const std::string kCabinet = std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet";
constexpr double kMaxExtentChange = 0.10;  // over the last half of the sequence
constexpr double kCabinetAteTol = 0.015;    // m, the tracking issue's bound on the real keyframes

TEST(OfflineMapper, CabinetIsOneDominantStableObject) {
  auto ds = open_tum_dataset(kCabinet);
  ASSERT_TRUE(ds.is_ok());
  ObjectSlamConfig cfg;
  cfg.track = false;  // motion-capture poses
  auto r = map_recording(*ds, cfg);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->slam->counters().mapped, static_cast<int>(ds->frames.size()));
  const auto& objs = r->slam->objects().objects();
  ASSERT_GE(objs.size(), 1u);
  const MapObject* dominant = &objs[0];
  int total_obs = 0;
  for (const auto& o : objs) {
    total_obs += o.n_observations;
    if (o.n_observations > dominant->n_observations) dominant = &o;
  }
  EXPECT_GE(dominant->n_observations, 0.8 * total_obs);
  EXPECT_GE(dominant->n_observations, 20);
  // Extent stability: every box over the last half within 10% of the final one.
  const auto& h = dominant->extent_history;
  const Eigen::Vector3d final_extent = dominant->box.extent;
  for (std::size_t i = h.size() / 2; i < h.size(); ++i) {
    const double change = ((h[i] - final_extent).cwiseAbs().array() / final_extent.array()).maxCoeff();
    EXPECT_LT(change, kMaxExtentChange) << "observation " << i;
  }
  ::testing::Test::RecordProperty("occupied_voxels", static_cast<int>(r->slam->octomap().num_occupied()));
}

TEST(OfflineMapper, OpoMapOutputsLoadBack) {
  const fs::path out = fs::path(::testing::TempDir()) / "map_cabinet";
  fs::remove_all(out);
  std::ostringstream o, e;
  ASSERT_EQ(apps::run_cli({"map", "--dataset", kCabinet, "--use-groundtruth-poses", "--out", out.string()}, o, e), 0) << e.str();
  for (const char* f : {"objects.json", "octomap.bt", "octomap.ot", "map.pcd", "map.ply", "trajectory.tum", "timing.json",
                        "config_used.yaml", "map.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  auto j = json::load_file((out / "objects.json").string());
  ASSERT_TRUE(j.is_ok());
  ASSERT_GE((*j)["objects"].size(), 1u);
  EXPECT_EQ((*j)["objects"][0]["extent"].size(), 3u);
  EXPECT_TRUE(fs::exists(out / "objects" / ((*j)["objects"][0]["id"].get<std::string>() + ".ply")));
  auto octo = load_octomap_occupied((out / "octomap.bt").string(), -1e9, nullptr);  // OctoMap reader
  ASSERT_TRUE(octo.is_ok()) << octo.status().message();
  EXPECT_GT(octo->size(), 1000u);
  auto pcd = load_pcd((out / "map.pcd").string());  // PCL reader
  ASSERT_TRUE(pcd.is_ok()) << pcd.status().message();
  EXPECT_GT(pcd->size(), 1000u);
  std::ifstream ply(out / "map.ply", std::ios::binary);
  std::string header, line;
  while (std::getline(ply, line) && line != "end_header") header += line + "\n";
  EXPECT_NE(header.find("element vertex " + std::to_string(pcd->size())), std::string::npos) << header;
  EXPECT_EQ(header.find("camera"), std::string::npos) << "non-standard camera element: " << header;
  // No temporary files left behind.
  for (const auto& f : fs::directory_iterator(out)) EXPECT_EQ(f.path().string().find(".tmp"), std::string::npos) << f.path();
}

TEST(OfflineMapper, TracksWithoutGroundTruthPosesAndReportsTheAte) {
  // The README's command: the cabinet keyframes mapped with tracked poses; tracking.json has the
  // per-frame status, the fallback count and the ATE against groundtruth.txt.
  std::ostringstream o, e;
  const fs::path out = fs::path(::testing::TempDir()) / "map_tracked";
  fs::remove_all(out);
  ASSERT_EQ(apps::run_cli({"map", "--dataset", kCabinet, "--out", out.string()}, o, e), 0) << e.str();
  EXPECT_NE(o.str().find("tracked 58 frames"), std::string::npos) << o.str();
  auto j = json::load_file((out / "tracking.json").string());
  ASSERT_TRUE(j.is_ok()) << j.status().message();
  EXPECT_EQ((*j)["per_frame"].size(), 58u);
  EXPECT_EQ((*j)["fallback_frames"].get<int>(), 0);
  EXPECT_LT((*j)["ate_rmse_m"].get<double>(), kCabinetAteTol);
  EXPECT_TRUE(fs::exists(out / "trajectory.tum"));
}

// The last pose of a TUM trajectory file.
Eigen::Isometry3d last_tum_pose(const fs::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') last = line;
  std::istringstream is(last);
  double t, x, y, z, qx, qy, qz, qw;
  if (!(is >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) throw std::runtime_error("no pose in " + file.string());
  return make_pose(Eigen::Vector3d(x, y, z), Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix());
}

TEST(OfflineMapper, ARobotsRecordingWithOdometryTracksWithTheWheeledPreset) {
  // A wheeled robot's recording: the look-around turn in the bedroom (the camera 0.3 m off the
  // chassis' centre, 1.1 m up), its odometry's yaw creeping 0.017 deg per frame about the
  // chassis, written in the TUM layout with odometry.txt. opo map with config/wheeled_robot.yaml
  // tracks it with the odometry as the prior and the walls as the yaw reference, which holds
  // the yaw the odometry loses; the recordings' preset has no structural reference.
  constexpr int kFrames = 80;
  constexpr double kTurnRate = 2 * M_PI / 30.0, kYawCreep = 0.0003;  // rad/s, rad per frame
  constexpr double kDriftShareLeft = 0.25;  // of the odometry's final yaw error, with the walls
  const test::Room room;
  const Eigen::Vector3d centre(room.scene.start.x(), room.scene.start.y(), 0.0);
  const fs::path dir = fs::path(::testing::TempDir()) / "robot_recording";
  fs::remove_all(dir);
  TumWriter writer(dir.string(), test::kinect());
  Eigen::Isometry3d T, odom;
  for (int i = 0; i < kFrames; ++i) {
    const auto [Ti, tw] = test::turning_camera(room, room.scene.start.z() + kTurnRate * 0.1 * i, kTurnRate);
    T = Ti;
    RgbdFrame f = room.frame(T, 0.1 * i, true, i, tw);
    f.T_world_camera = T;
    const Eigen::Matrix3d Rd = so3_exp({0, 0, kYawCreep * i});
    odom = make_pose(centre - Rd * centre, Rd) * T;
    ASSERT_TRUE(writer.add(f, odom).is_ok());
  }
  ASSERT_TRUE(writer.finish().is_ok());
  auto final_yaw_error_deg = [&](const std::string& name, const std::vector<std::string>& extra, json::Json* tracking) {
    std::ostringstream o, e;
    const fs::path out = fs::path(::testing::TempDir()) / name;
    fs::remove_all(out);
    std::vector<std::string> args = {"map", "--dataset", dir.string(), "--out", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    EXPECT_EQ(apps::run_cli(args, o, e), 0) << e.str();
    auto j = json::load_file((out / "tracking.json").string());
    if (!j) throw std::runtime_error(j.status().message());
    *tracking = *j;
    return rotation_angle_between(last_tum_pose(out / "trajectory.tum").linear(), T.linear()) * 180.0 / M_PI;
  };
  json::Json wheeled, plain;
  const double wheeled_deg =
      final_yaw_error_deg("robot_wheeled", {"--config", std::string(OPO_SOURCE_DIR) + "/config/wheeled_robot.yaml"}, &wheeled);
  const double plain_deg = final_yaw_error_deg("robot_plain", {}, &plain);
  const double odometry_deg = rotation_angle_between(odom.linear(), T.linear()) * 180.0 / M_PI;
  test::record("summary", "robot recording, %d frames turning with the odometry's yaw creeping: final rotation error "
               "of the odometry %.3f deg, opo map with config/wheeled_robot.yaml %.3f deg (%d frames of structural "
               "yaw), with the recordings' preset %.3f deg\n", kFrames, odometry_deg, wheeled_deg,
               wheeled["structural_yaw_frames"].get<int>(), plain_deg);
  EXPECT_TRUE(wheeled["odometry"].get<bool>());
  EXPECT_EQ(wheeled["fallback_frames"].get<int>(), 0);
  EXPECT_GT(wheeled["structural_yaw_frames"].get<int>(), kFrames / 2);
  EXPECT_EQ(plain["structural_yaw_frames"].get<int>(), 0);
  EXPECT_LT(wheeled_deg, kDriftShareLeft * odometry_deg);
}

TEST(OfflineMapper, BadInputsAreClearErrorsWithoutOutputs) {
  std::ostringstream o, e;
  const fs::path out = fs::path(::testing::TempDir()) / "map_bad";
  fs::remove_all(out);
  const fs::path empty = fs::path(::testing::TempDir()) / "empty_ds";
  fs::remove_all(empty);
  fs::create_directories(empty);
  std::ofstream(empty / "rgb.txt") << "# none\n";
  std::ofstream(empty / "depth.txt") << "# none\n";
  std::ofstream(empty / "camera.yaml") << "fx: 525\nfy: 525\ncx: 319.5\ncy: 239.5\n";
  std::ostringstream o2, e2;
  EXPECT_NE(apps::run_cli({"map", "--dataset", empty.string(), "--use-groundtruth-poses", "--out", out.string()}, o2, e2), 0);
  EXPECT_NE(e2.str().find("no usable frames"), std::string::npos) << e2.str();
  EXPECT_FALSE(fs::exists(out / "objects.json"));
  // A truncated depth PNG in the middle of the sequence: exit non-zero, nothing written.
  const fs::path broken = fs::path(::testing::TempDir()) / "broken_ds";
  fs::remove_all(broken);
  fs::create_directories(broken / "depth");
  for (const char* f : {"rgb.txt", "depth.txt", "groundtruth.txt", "camera.yaml"}) fs::copy_file(fs::path(kCabinet) / f, broken / f);
  fs::create_directory_symlink(fs::path(kCabinet) / "rgb", broken / "rgb");
  for (const auto& f : fs::directory_iterator(fs::path(kCabinet) / "depth")) fs::copy_file(f.path(), broken / "depth" / f.path().filename());
  {
    const fs::path victim = broken / "depth" / "1341841280.1825.png";
    std::ifstream in(victim, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    in.close();
    std::ofstream(victim, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 4);
  }
  std::ostringstream o3, e3;
  EXPECT_EQ(apps::run_cli({"map", "--dataset", broken.string(), "--use-groundtruth-poses", "--out", out.string()}, o3, e3), 1);
  EXPECT_NE(e3.str().find("cannot be decoded"), std::string::npos) << e3.str();
  EXPECT_FALSE(fs::exists(out / "objects.json"));
  EXPECT_FALSE(fs::exists(out / "octomap.bt"));
  // A depth image of the wrong size.
  {
    const fs::path victim = broken / "depth" / "1341841280.1825.png";
    fs::remove(victim);
    fs::copy_file(fs::path(kCabinet) / "rgb" / "1341841280.1825.jpg", victim);  // 8-bit colour, not depth
    std::ostringstream o4, e4;
    EXPECT_EQ(apps::run_cli({"map", "--dataset", broken.string(), "--use-groundtruth-poses", "--out", out.string()}, o4, e4), 1);
    EXPECT_NE(e4.str().find("is not 16-bit single channel"), std::string::npos) << e4.str();
    EXPECT_FALSE(fs::exists(out / "objects.json"));
  }
  // A non-monotonic timestamp.
  {
    std::ifstream in(broken / "rgb.txt");
    std::string text((std::istreambuf_iterator<char>(in)), {});
    in.close();
    const auto pos = text.find("1341841280.1825 rgb");
    text.replace(pos, 15, "1341841270.0000");
    std::ofstream(broken / "rgb.txt", std::ios::trunc) << text;
    std::ostringstream o5, e5;
    EXPECT_EQ(apps::run_cli({"map", "--dataset", broken.string(), "--use-groundtruth-poses", "--out", out.string()}, o5, e5), 2);
    EXPECT_NE(e5.str().find("rgb.txt:5: timestamp 1341841270.0000 is not after the previous one"), std::string::npos) << e5.str();
  }
  // An output folder that cannot be created (a file is in the way).
  {
    const fs::path file = fs::path(::testing::TempDir()) / "map_out_is_a_file";
    { std::ofstream(file) << "x"; }
    std::ostringstream o6, e6;
    EXPECT_EQ(apps::run_cli({"map", "--dataset", kCabinet, "--use-groundtruth-poses", "--out", file.string()}, o6, e6), 2);
    EXPECT_NE(e6.str().find("exists and is not a directory"), std::string::npos) << e6.str();
  }
  // Ground truth that matches no frame's time: nothing gets a pose, so nothing is mapped.
  {
    const fs::path shifted = fs::path(::testing::TempDir()) / "shifted_ds";
    fs::remove_all(shifted);
    fs::create_directories(shifted);
    for (const char* f : {"rgb.txt", "depth.txt", "camera.yaml"}) fs::copy_file(fs::path(kCabinet) / f, shifted / f);
    for (const char* d : {"rgb", "depth"}) fs::create_directory_symlink(fs::path(kCabinet) / d, shifted / d);
    std::ifstream in(fs::path(kCabinet) / "groundtruth.txt");
    std::ofstream gt(shifted / "groundtruth.txt");
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      double t;
      fields >> t;
      gt << std::fixed << t + 1000.0 << fields.rdbuf() << "\n";
    }
    gt.close();
    std::ostringstream o7, e7;
    EXPECT_EQ(apps::run_cli({"map", "--dataset", shifted.string(), "--use-groundtruth-poses", "--out", out.string()}, o7, e7), 1);
    EXPECT_NE(e7.str().find("nothing was mapped"), std::string::npos) << e7.str();
  }
  EXPECT_FALSE(fs::exists(out)) << "a failed run left its output folder behind";
}

TEST(OfflineMapper, ConfigRoundTripsAndRejectsBadKeysWithFileLineAndKey) {
  const fs::path dir = fs::path(::testing::TempDir()) / "map_cfg";
  fs::create_directories(dir);
  SimConfig c;
  c.slam.objects.min_normal_support = 2.0;  // always the smallest footprint
  c.slam.tracking.gate_m = {0.2, 0.1};
  c.slam.tracking.level_stride = {8, 4};
  c.slam.tracking.level_search_radius = {3, 2};
  std::ofstream(dir / "used.yaml") << config_to_yaml(c);
  SimConfig back;
  ASSERT_TRUE(load_config_file((dir / "used.yaml").string(), &back).is_ok());
  EXPECT_EQ(config_to_yaml(back), config_to_yaml(c));
  EXPECT_EQ(back.slam.objects.min_normal_support, 2.0);
  EXPECT_EQ(back.slam.tracking.gate_m, c.slam.tracking.gate_m);
  struct Bad {
    const char* yaml;
    const char* where;  // file:line:col: key
    const char* what;
  };
  for (const Bad& b : {Bad{"slam:\n  objects:\n    min_normal_support: -0.5\n", "bad.yaml:3:25: slam.objects.min_normal_support",
                           "must be >= 0"},
                       Bad{"slam:\n  tracking:\n    max_rnage_m: 4\n", "bad.yaml:3:5: slam.tracking.max_rnage_m", "unknown key"},
                       Bad{"slam:\n  octomap:\n    pixel_stride: two\n", "bad.yaml:3:19: slam.octomap.pixel_stride",
                           "expected an integer"},
                       Bad{"sim:\n  sensor:\n    seed: -1\n", "bad.yaml:3:11: sim.sensor.seed", "expected an integer in [0,"},
                       Bad{"slam:\n  tracking:\n    level_stride: [8, 4]\n", "bad.yaml:3:19: slam.tracking.level_stride",
                           "one entry per gate_m level"},
                       Bad{"active:\n  method: spiral\n", "bad.yaml:2:11: active.method", "expected one of opo|orbit"}}) {
    std::ofstream(dir / "bad.yaml") << b.yaml;
    SimConfig cfg;
    const Status s = load_config_file((dir / "bad.yaml").string(), &cfg);
    ASSERT_FALSE(s.is_ok()) << b.yaml;
    EXPECT_TRUE(s.is_usage_error()) << s.message();
    EXPECT_NE(s.message().find(b.where), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(b.what), std::string::npos) << s.message();
    std::ostringstream o, e;
    EXPECT_EQ(apps::run_cli({"map", "--dataset", kCabinet, "--config", (dir / "bad.yaml").string(), "--out",
                             (dir / "out").string()}, o, e), 2);
    EXPECT_NE(e.str().find(b.where), std::string::npos) << e.str();
  }
}

TEST(OfflineMapper, TheDefaultsAreTheRecordingsPreset) {
  SimConfig preset;
  ASSERT_TRUE(load_config_file(std::string(OPO_SOURCE_DIR) + "/config/tum_rgbd.yaml", &preset).is_ok());
  EXPECT_EQ(config_to_yaml(preset), config_to_yaml(SimConfig()));
}

}  // namespace
}  // namespace opo
