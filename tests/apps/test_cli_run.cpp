// opo run on the real TUM cabinet: every output, the floor against the motion-capture frame's,
// and every plan checked against the run's own octomap.bt by a brute-force sphere-voxel test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "opo/apps/cli.h"
#include "opo/core/json.h"
#include "opo/datasets/tum.h"
#include "opo/eval/object_eval.h"
#include "opo/eval/sim_metrics.h"
#include "opo/eval/trajectory_metrics.h"
#include "opo/planning/distance_field.h"
#include "opo/robot/kinematics.h"
#include "opo/robot/robot_model.h"
#include "opo/sim/scene.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

const std::string kCabinet = std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet";
// The bounds for the floor estimate against the motion-capture floor (z = 0 there).
constexpr double kFloorHeightTolM = 0.02;
constexpr double kFloorTiltTolDeg = 1.0;
// Voxels the planner treats as obstacles: above the floor's speckle (ActiveConfig default).
constexpr double kObstacleMinHeightM = 0.15;
// A simulator recording replayed: the objects within the simulator run's own accuracy.
constexpr double kReplaySizeIouTol = 0.05;
constexpr double kReplayCentreTolM = 0.03;

struct CliRun {
  int code;
  std::string out, err;
};

CliRun run(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = apps::run_cli(args, out, err);
  return {code, out.str(), err.str()};
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / name;
  fs::remove_all(d);
  return d;
}

json::Json load(const fs::path& p) {
  auto j = json::load_file(p.string());
  EXPECT_TRUE(j.is_ok()) << p;
  return j.is_ok() ? *j : json::Json();
}

// TUM trajectory file -> (stamps, poses).
void read_tum(const fs::path& p, std::vector<double>* t, std::vector<Eigen::Isometry3d>* T) {
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    double s, x, y, z, qx, qy, qz, qw;
    is >> s >> x >> y >> z >> qx >> qy >> qz >> qw;
    Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
    P.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    P.translation() = Eigen::Vector3d(x, y, z);
    t->push_back(s);
    T->push_back(P);
  }
}

// Every state of every plan: no avoidance sphere overlaps an occupied voxel cube of the
// reloaded map (brute force over all voxels), no arm sphere reaches below the floor.
void expect_plans_clear_of(const fs::path& out, const json::Json& objects) {
  double res = 0.0;
  auto occ = load_octomap_occupied((out / "octomap.bt").string(), kObstacleMinHeightM, &res);
  ASSERT_TRUE(occ.is_ok()) << occ.status().message();
  ASSERT_GT(occ->size(), 1000u);
  auto robot = load_robot_yaml(std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml");
  ASSERT_TRUE(robot.is_ok());
  const Kinematics kin(*robot);
  int plans = 0;
  for (const auto& c : objects["clusters"]) {
    if (!c.contains("plan")) continue;
    ++plans;
    const json::Json plan = load(out / c["plan"]["folder"].get<std::string>() / "plan.json");
    ASSERT_EQ(plan["states"].size(), 240u);
    for (const auto& st : plan["states"]) {
      RobotConfig q;
      for (int k = 0; k < 3; ++k) q[k] = st["base"][k].get<double>();
      for (int k = 0; k < kNumJoints; ++k) q[3 + k] = st["joints"][k].get<double>();
      const KinematicState ks = kin.compute(q);
      for (std::size_t s = 0; s < ks.sphere_centers_world.size(); ++s) {
        const Eigen::Vector3d& p = ks.sphere_centers_world[s];
        const double r = robot->spheres[s].radius_m;
        for (const Eigen::Vector3d& v : *occ) {
          const Eigen::Vector3d d = ((p - v).cwiseAbs() - Eigen::Vector3d::Constant(0.5 * res)).cwiseMax(0.0);
          ASSERT_GT(d.norm(), r) << "plan of cluster " << c["id"] << ": sphere " << s << " at " << p.transpose()
                                 << " touches the voxel at " << v.transpose();
        }
        if (robot->spheres[s].on_arm()) {
          EXPECT_GT(p.z(), r) << "sphere " << s << " below the floor";
        }
      }
    }
  }
  EXPECT_GE(plans, 1);
}

TEST(CliRun, CabinetWithMotionCapturePosesWritesEveryOutput) {
  const fs::path out = fresh_dir("run_cabinet_gt");
  const CliRun r = run({"run", "--dataset", kCabinet, "--use-groundtruth-poses", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"report.md", "map.png", "run.json", "objects.json", "octomap.bt", "octomap.ot", "map.pcd", "map.ply",
                        "trajectory.tum", "config_used.yaml", "objects/0.ply", "ellipsoids.ply"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const json::Json run_json = load(out / "run.json");
  // Motion-capture poses are gravity-aligned: only the floor's height is corrected, and the
  // estimate is the motion-capture frame's floor.
  EXPECT_FALSE(run_json["floor"]["rotated"].get<bool>());
  EXPECT_LE(run_json["floor"]["tilt_deg"].get<double>(), kFloorTiltTolDeg);
  EXPECT_LE(std::abs(run_json["floor"]["height_m"].get<double>()), kFloorHeightTolM);
  const json::Json objects = load(out / "objects.json");
  ASSERT_GE(objects["clusters"].size(), 1u);
  for (const auto& c : objects["clusters"]) {
    EXPECT_GE(c["observed_share"].get<double>(), 0.0);
    EXPECT_LE(c["observed_share"].get<double>(), 1.0);
    if (c.contains("plan")) {
      for (const char* f : {"plan.json", "camera.tum", "plan.png"})
        EXPECT_TRUE(fs::exists(out / c["plan"]["folder"].get<std::string>() / f)) << f;
    }
  }
  // The cabinet stands on the floor: its box's bottom at z = 0 within the box fit's slack.
  const auto& cab = objects["clusters"][0];
  EXPECT_NEAR(cab["center"][2].get<double>() - 0.5 * cab["extent"][2].get<double>(), 0.0, kFloorHeightTolM);
  EXPECT_NE(r.out.find("plan 1: "), std::string::npos) << r.out;
  expect_plans_clear_of(out, objects);
}

TEST(CliRun, CabinetTrackedIsLevelledOnTheMotionCaptureFloor) {
  const fs::path out = fresh_dir("run_cabinet_tracked");
  const CliRun r = run({"run", "--dataset", kCabinet, "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const json::Json run_json = load(out / "run.json");
  EXPECT_TRUE(run_json["floor"]["rotated"].get<bool>());
  ASSERT_TRUE(run_json.contains("tracking"));
  // The levelled frame's floor (z = 0) seen from the motion-capture frame: align the levelled
  // trajectory to the ground truth (rigid, least squares), map the plane across.
  std::vector<double> t_est, t_gt;
  std::vector<Eigen::Isometry3d> T_est, T_gt;
  read_tum(out / "trajectory.tum", &t_est, &T_est);
  read_tum(fs::path(kCabinet) / "groundtruth.txt", &t_gt, &T_gt);
  std::vector<Eigen::Vector3d> from, to;
  for (const auto& [i, j] : associate_by_time(t_est, t_gt, 0.02)) {
    from.push_back(T_est[i].translation());
    to.push_back(T_gt[j].translation());
  }
  ASSERT_GE(from.size(), 50u);
  const Eigen::Isometry3d A = umeyama_rigid(from, to);
  const Eigen::Vector3d n = A.linear() * Eigen::Vector3d::UnitZ();
  const double tilt_deg = std::acos(std::min(1.0, n.z())) * 180.0 / M_PI;
  EXPECT_LE(tilt_deg, kFloorTiltTolDeg);
  ::testing::Test::RecordProperty("levelled_floor_tilt_in_mocap_deg", std::to_string(tilt_deg));
  // The floor's height is checked against the map's own content: the cabinet stands on it.
  // Through the trajectory's alignment the plane's height would also carry the aligned
  // trajectory's own error (the tracker's drift), not only the floor's; it is recorded.
  const json::Json objects = load(out / "objects.json");
  ASSERT_GE(objects["clusters"].size(), 1u);
  const auto& cab = objects["clusters"][0];
  EXPECT_NEAR(cab["center"][2].get<double>() - 0.5 * cab["extent"][2].get<double>(), 0.0, kFloorHeightTolM);
  const Eigen::Vector3d under_cabinet = A * Eigen::Vector3d(cab["center"][0].get<double>(), cab["center"][1].get<double>(), 0.0);
  ::testing::Test::RecordProperty("levelled_floor_height_in_mocap_m", std::to_string(under_cabinet.z()));
  expect_plans_clear_of(out, objects);
}

// The objects of an objects.json as labelled boxes.
std::vector<LabelledBox> boxes_of(const json::Json& objects) {
  std::vector<LabelledBox> out;
  for (const auto& o : objects["objects"]) {
    LabelledBox b;
    b.id = o["id"].get<std::string>();
    b.label = o["label"].get<std::string>();
    for (int k = 0; k < 3; ++k) {
      b.box.center[k] = o["center"][k].get<double>();
      b.box.extent[k] = o["extent"][k].get<double>();
    }
    b.box.yaw_rad = o["yaw_rad"].get<double>();
    out.push_back(b);
  }
  return out;
}

// A new user's recording: the look-around of an unseen generated scene, written by
// opo sim --save-frames; opo run with only --dataset and --out.
TEST(CliRun, ASimulatorRecordingReplaysToTheSimulatorsOwnAccuracy) {
  const fs::path dir = fresh_dir("run_replay");
  fs::create_directories(dir);
  std::ofstream(dir / "look.yaml") << "active:\n  max_targets: 0\n";
  const std::string sim_out = (dir / "sim").string();
  const CliRun sim = run({"sim", "--scene", "generated:25", "--method", "opo", "--save-frames", "--config",
                          (dir / "look.yaml").string(), "--out", sim_out});
  ASSERT_EQ(sim.code, 0) << sim.err;
  const fs::path out = dir / "run";
  const CliRun r = run({"run", "--dataset", sim_out + "/opo/frames", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "report.md"));
  // The simulator's truth, and the simulator run's own score of its map.
  ASSERT_EQ(run({"scene", "generate", "--seed", "25", "--out", (dir / "scene.yaml").string()}).code, 0);
  auto scene = load_scene((dir / "scene.yaml").string());
  ASSERT_TRUE(scene.is_ok()) << scene.status().message();
  const json::Json sim_metrics = load(fs::path(sim_out) / "opo" / "metrics.json");
  const MapScore replay = evaluate_object_map(truth_boxes(*scene), boxes_of(load(out / "objects.json")));
  ::testing::Test::RecordProperty("replay_size_iou", std::to_string(replay.mean_size_iou));
  ::testing::Test::RecordProperty("sim_size_iou", std::to_string(sim_metrics["mean_size_iou"].get<double>()));
  ::testing::Test::RecordProperty("replay_trans_err_m", std::to_string(replay.mean_trans_err_m));
  ::testing::Test::RecordProperty("sim_trans_err_m", std::to_string(sim_metrics["mean_trans_err_m"].get<double>()));
  EXPECT_EQ(replay.missed, sim_metrics["objects_missed"].get<int>());
  EXPECT_GE(replay.mean_size_iou, sim_metrics["mean_size_iou"].get<double>() - kReplaySizeIouTol);
  EXPECT_LE(replay.mean_trans_err_m, sim_metrics["mean_trans_err_m"].get<double>() + kReplayCentreTolM);
  // The floor of the simulator's room is z = 0 and its first pose exact: levelling moves little.
  const json::Json run_json = load(out / "run.json");
  EXPECT_LE(run_json["floor"]["tilt_deg"].get<double>(), kFloorTiltTolDeg);
  EXPECT_LE(std::abs(run_json["floor"]["height_m"].get<double>()), kFloorHeightTolM);
  // After the look-around alone some cluster is not observed well and gets a plan.
  const json::Json objects = load(out / "objects.json");
  int planned = 0;
  for (const auto& c : objects["clusters"]) planned += c.contains("plan");
  EXPECT_GE(planned, 1) << r.out;
}

TEST(CliRun, ARecordingWithoutFramesFailsAndWritesNothing) {
  const fs::path data = fresh_dir("run_empty_data");
  fs::create_directories(data);
  std::ofstream(data / "rgb.txt") << "# nothing\n";
  std::ofstream(data / "depth.txt") << "# nothing\n";
  const fs::path out = fresh_dir("run_empty_out");
  const CliRun r = run({"run", "--dataset", data.string(), "--out", out.string()});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("opo run"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace opo
