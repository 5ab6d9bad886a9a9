// `opo sim` end to end on a small scene (one nightstand), its outputs and its failure behaviour.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include "opo/apps/cli.h"
#include "opo/core/json.h"
#include "opo/sim/renderer.h"
#include "opo/sim/robot_body.h"
#include "opo/sim/scene.h"
#include "opo/sim/sensor.h"
#include "opo/eval/sim_metrics.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

constexpr double kMinSizeIou = 0.6;      // a nightstand observed from every side (estimated poses)
constexpr double kMaxTransErrM = 0.08;
constexpr double kMaxAteM = 0.1;          // tracked camera vs truth over the run (m)
// Plan from the estimated pose, executed from the true one; the round's frames include its
// approach, which turns on the spot to the path search's first segment before it looks.
constexpr double kMinCompleteViewRate = 0.25;

fs::path small_scene() {
  // One file per test process: ctest -j runs these tests in parallel processes, and a shared
  // path let one test truncate the scene while another was reading it.
  const fs::path p = fs::path(::testing::TempDir()) / ("opo_sim_small_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(p) << "name: small\nroom: {min: [-3.5, -3.5], max: [3.5, 3.5], wall_height_m: 2.5}\nobjects:\n"
                   << "  - {id: stand, label: nightstand, mesh: " << OPO_DATASETS_DIR
                   << "/meshes/aws_NightStand_01/aws_NightStand_01_visual.DAE, xyz: [0.0, 0.0, 0.0], yaw_rad: 0.4}\n"
                   << "robot: {config: " << OPO_SOURCE_DIR
                   << "/robot/config/wam_diffdrive.yaml, start: [-2.6, -0.8, 0.0], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}\n";
  return p;
}

TEST(CliSim, SmallSceneClosedLoopWritesEveryResult) {
  const fs::path out = fs::path(::testing::TempDir()) / "opo_sim_small_out";
  fs::remove_all(out);
  std::ostringstream o, e;
  ASSERT_EQ(apps::run_cli({"sim", "--scene", small_scene().string(), "--method", "opo", "--out", out.string(),
                           "--frame-rate", "5"},
                          o, e),
            0)
      << e.str();
  for (const char* f : {"metrics.json", "objects.json", "trajectory.tum", "ground_truth.tum", "odometry.tum", "frames.csv",
                        "config_used.yaml", "map.png", "octomap.bt"})
    EXPECT_TRUE(fs::is_regular_file(out / "opo" / f)) << f;
  // config_used.yaml is a complete config: read back, it is the run's (the preset at 5 Hz).
  SimConfig used;
  ASSERT_TRUE(load_config_file((out / "opo" / "config_used.yaml").string(), &used).is_ok());
  EXPECT_EQ(used.sim.executor.frame_rate_hz, 5.0);
  EXPECT_TRUE(used.slam.tracking.wall_position);
  auto m = json::load_file((out / "opo" / "metrics.json").string());
  ASSERT_TRUE(m.is_ok()) << m.status().message();
  EXPECT_EQ((*m)["scene"], "small");
  EXPECT_EQ((*m)["method"], "opo");
  EXPECT_EQ((*m)["poses"], "estimated");  // the tracker's poses by default
  EXPECT_LT((*m)["ate_rmse_m"].get<double>(), kMaxAteM);
  EXPECT_EQ((*m)["tracking_fallback_frames"].get<int>(), 0);
  EXPECT_GT((*m)["tracking_structural_yaw_frames"].get<int>(), 0);  // the small room's walls, by default
  EXPECT_GT((*m)["tracking_wall_position_frames"].get<int>(), 0);    // and their offsets
  ASSERT_EQ((*m)["objects"].size(), 1u);
  EXPECT_GT((*m)["objects"][0]["size_iou"].get<double>(), kMinSizeIou);
  EXPECT_LT((*m)["objects"][0]["trans_err_m"].get<double>(), kMaxTransErrM);
  EXPECT_EQ((*m)["self_observation_frame_rate"].get<double>(), 0.0);
  EXPECT_EQ((*m)["floor_contact_frames"].get<int>(), 0);
  EXPECT_GT((*m)["complete_view_frame_rate"].get<double>(), kMinCompleteViewRate);
  EXPECT_GT((*m)["chassis_path_length_m"].get<double>(), 3.0);
  EXPECT_NE(o.str().find("size IoU"), std::string::npos);
  // frames.csv: the header, then one line per frame with the tracker's verdict (no fallback here).
  std::ifstream csv(out / "opo" / "frames.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line.rfind("t_s,phase,round,tracking,", 0), 0u) << line;
  int lines = 0, tracked = 0, observation = 0;
  while (std::getline(csv, line)) {
    ++lines;
    tracked += line.find(",tracked,") != std::string::npos || line.find(",initialised,") != std::string::npos ||
               line.find(",odometry_only,") != std::string::npos;
    observation += line.find(",observation,") != std::string::npos;
    EXPECT_EQ(line.find(",fallback,"), std::string::npos) << line;
  }
  EXPECT_EQ(lines, (*m)["frames"].get<int>());
  EXPECT_EQ(tracked, lines);
  EXPECT_EQ(observation, (*m)["observation_frames"].get<int>());
  // Every plan the loop made, as opo plan writes it: one per target at least.
  const int targets = static_cast<int>((*m)["targets"].size());
  ASSERT_GT(targets, 0);
  for (int k = 1; k <= targets; ++k) {
    auto plan = json::load_file((out / "opo" / "plans" / ("target" + std::to_string(k) + "_plan0.json")).string());
    ASSERT_TRUE(plan.is_ok()) << plan.status().message();
    EXPECT_EQ((*plan)["method"], "opo");
    EXPECT_GT((*plan)["states"].size(), 0u);
  }
}

// The output set is put in place whole at the end (OutputSet): a run that fails leaves a
// previous run's folder as it was, and no staging folder beside it.
TEST(CliSim, AFailedRunLeavesThePreviousRunAsItWas) {
  const fs::path out = fs::path(::testing::TempDir()) / "opo_sim_fail_out";
  fs::remove_all(out);
  fs::create_directories(out / "opo");
  std::ofstream(out / ".opo_output") << "";
  std::ofstream(out / "opo" / "metrics.json") << "{\"previous\": true}";
  std::ostringstream o, e;
  EXPECT_EQ(apps::run_cli({"sim", "--scene", small_scene().string(), "--method", "opo", "--out", out.string(),
                           "--config", (out / "missing.yaml").string()},
                          o, e),
            2);
  std::ifstream in(out / "opo" / "metrics.json");
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(in)), {}), "{\"previous\": true}");
  for (const auto& entry : fs::directory_iterator(out.parent_path()))
    EXPECT_NE(entry.path().filename().string().rfind(".opo_sim_fail_out.", 0), 0u) << entry.path();
}

TEST(CliSim, BadSceneAndFlagsAreUsageErrors) {
  std::ostringstream o, e;
  EXPECT_EQ(apps::run_cli({"sim", "--scene", "no_such_scene", "--out", "/tmp/x"}, o, e), 2);
  EXPECT_NE(e.str().find("no_such_scene"), std::string::npos);
  const fs::path bad = fs::path(::testing::TempDir()) / "opo_sim_bad.yaml";
  std::ofstream(bad) << "name: bad\nroom: {min: [-3, -3], max: [3, 3]}\nobjects: []\nrobot: {config: x.yaml, start: [0, 0, 0]}\ncolour: red\n";
  std::ostringstream o2, e2;
  EXPECT_EQ(apps::run_cli({"sim", "--scene", bad.string(), "--out", "/tmp/x"}, o2, e2), 2);
  EXPECT_NE(e2.str().find("colour"), std::string::npos) << e2.str();
  std::ostringstream o3, e3;
  EXPECT_EQ(apps::run_cli({"sim", "--scene", bad.string(), "--method", "spiral", "--out", "/tmp/x"}, o3, e3), 2);
  // A config file: an unknown key, a wrong type and a value out of range name file:line:key.
  const fs::path cfg = fs::path(::testing::TempDir()) / ("opo_sim_cfg_" + std::to_string(::getpid()) + ".yaml");
  for (const auto& [yaml, where] : std::vector<std::pair<std::string, std::string>>{
           {"active:\n  max_tragets: 3\n", ":2:3: active.max_tragets"},
           {"planner:\n  num_states: many\n", ":2:15: planner.num_states"},
           {"sim:\n  executor:\n    frame_rate_hz: 0\n", ":3:20: sim.executor.frame_rate_hz"},
           {"slam:\n  tracking:\n    wall_position: true\n    manhattan_sigma_rad: 0\n", ":3:20: slam.tracking.wall_position"}}) {
    std::ofstream(cfg) << yaml;
    std::ostringstream o4, e4;
    EXPECT_EQ(apps::run_cli({"sim", "--scene", "bedroom", "--config", cfg.string(), "--out", "/tmp/x"}, o4, e4), 2) << yaml;
    EXPECT_NE(e4.str().find(cfg.string() + where), std::string::npos) << e4.str();
  }
}

TEST(CliSim, DescribeListsTrueBoxesOfABundledScene) {
  std::ostringstream o, e;
  ASSERT_EQ(apps::run_cli({"sim", "--scene", std::string(OPO_DATASETS_DIR) + "/scenes/bedroom.yaml", "--describe"}, o, e),
            0)
      << e.str();
  EXPECT_NE(o.str().find("nightstand_2"), std::string::npos);
  EXPECT_NE(o.str().find("desk_chair"), std::string::npos);
}

}  // namespace
}  // namespace opo

// The simulator's evaluator: a frame rendered with the arm folded so the camera sees the robot's
// own body has robot pixels (but no mask), and the run's self-observation rate counts it.

namespace opo {
namespace {

TEST(SimMetrics, FramesShowingTheRobotAreCountedAsSelfObservation) {
  auto scene = load_scene(small_scene().string());
  ASSERT_TRUE(scene.is_ok()) << scene.status().message();
  const Kinematics kin(scene->robot);
  Renderer r;
  r.add_mesh(scene->room_mesh(), 0);
  r.commit();
  RobotConfig away = RobotConfig::Zero();
  away[3] = M_PI / 2;
  away[6] = 0.3;
  RobotConfig down = away;
  down[4] = 0.9;  // shoulder forward, elbow folded: the camera looks back at the base
  down[6] = 2.2;
  SimRun run;
  run.scene = "small";
  run.method = "opo";
  run.objects = std::make_shared<ObjectMap>();
  for (const RobotConfig& c : {away, down, away, away}) {
    const PinholeCamera& K = scene->robot.camera.intrinsics;
    const RenderOutput out = r.render(K, kin.camera_pose(c), robot_body_mesh(kin, c), kRobotLabel);
    SensorStats st;
    const RgbdFrame f = apply_sensor_model(out, K, CameraTwist{}, SensorModelConfig{}, 0, 0.0, &st);
    for (auto m : f.instance_mask) ASSERT_NE(m, kRobotLabel);
    SimFrameRecord rec;
    rec.phase = SimPhase::kObservation;
    rec.config_true = c;
    rec.sensor = st;
    run.frames.push_back(rec);
  }
  EXPECT_EQ(run.frames[0].sensor.robot_pixels, 0);
  EXPECT_GT(run.frames[1].sensor.robot_pixels, 500);
  const SimMetrics m = compute_sim_metrics(*scene, run);
  EXPECT_EQ(m.observation_frames, 4);
  EXPECT_DOUBLE_EQ(m.self_observation_frame_rate, 0.25);
}

}  // namespace
}  // namespace opo

namespace opo {
namespace {

TEST(CliScene, GenerateWritesTheSceneThatGeneratedNLoads) {
  const fs::path out = fs::path(::testing::TempDir()) / ("opo_generated_" + std::to_string(::getpid()) + ".yaml");
  std::ostringstream o, e;
  ASSERT_EQ(apps::run_cli({"scene", "generate", "--seed", "5", "--out", out.string()}, o, e), 0) << e.str();
  std::ostringstream from_file, from_memory, e2, e3;
  ASSERT_EQ(apps::run_cli({"sim", "--scene", out.string(), "--describe"}, from_file, e2), 0) << e2.str();
  ASSERT_EQ(apps::run_cli({"sim", "--scene", "generated:5", "--describe"}, from_memory, e3), 0) << e3.str();
  // The same objects and boxes (the first line names the source).
  const std::string a = from_file.str(), b = from_memory.str();
  EXPECT_EQ(a.substr(a.find('\n')), b.substr(b.find('\n')));
  std::ostringstream o4, e4;
  EXPECT_EQ(apps::run_cli({"sim", "--scene", "generated:-3", "--describe"}, o4, e4), 2);
  EXPECT_NE(e4.str().find("expected generated:N"), std::string::npos) << e4.str();
  std::ostringstream o5, e5;
  EXPECT_EQ(apps::run_cli({"scene", "generate", "--out", out.string()}, o5, e5), 2);  // --seed is required
  fs::remove(out);
}

}  // namespace
}  // namespace opo
