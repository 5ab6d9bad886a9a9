#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "opo/apps/cli.h"
#include "opo/core/io.h"
#include "opo/core/json.h"
#include "opo/core/stderr_capture.h"
#include "opo/planning/planner_config.h"
#include "opo/sim/closed_loop.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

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

std::vector<std::string> files_in(const fs::path& d) {
  std::vector<std::string> names;
  if (!fs::exists(d)) return names;
  for (const auto& e : fs::directory_iterator(d)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(CliPlan, WritesPlanCameraTrajectoryAndFigure) {
  const fs::path out = fresh_dir("plan_ok");
  const CliRun r = run({"plan", "--object", "2 1 0.4 0.3 1.0 0.6 0.8", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(files_in(out), (std::vector<std::string>{".opo_output", "camera.tum", "config_used.yaml", "plan.json", "plan.png"}));
  // config_used.yaml is the common schema's planner section: opo plan and opo sim read it back.
  auto back = load_planner_config((out / "config_used.yaml").string());
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_EQ(planner_config_to_yaml(*back), planner_config_to_yaml(PlannerConfig()));
  SimConfig sim;
  EXPECT_TRUE(load_config_file((out / "config_used.yaml").string(), &sim).is_ok());
  auto j = json::load_file((out / "plan.json").string());
  ASSERT_TRUE(j.is_ok());
  EXPECT_EQ((*j)["method"], "opo");
  EXPECT_EQ((*j)["states"].size(), 240u);
  EXPECT_EQ((*j)["execution"].size(), 240u);
  EXPECT_EQ((*j)["states"][0]["joints"].size(), 7u);
  // The loop is held to 0.9 of the orbit's circle length, which costs this box a few complete
  // views (measured 0.927; 1.000 without the path budget).
  EXPECT_GE((*j)["metrics"]["completeness_rate"].get<double>(), 0.9);
  EXPECT_TRUE((*j)["solver"]["optimised"].get<bool>());
  // camera.tum: a header line, then 240 lines of exactly 8 columns.
  std::ifstream tum(out / "camera.tum");
  std::string line;
  int rows = 0;
  while (std::getline(tum, line)) {
    if (line[0] == '#') continue;
    std::istringstream ls(line);
    std::vector<std::string> cols{std::istream_iterator<std::string>(ls), {}};
    EXPECT_EQ(cols.size(), 8u) << line;
    EXPECT_NE(line.back(), ' ');
    ++rows;
  }
  EXPECT_EQ(rows, 240);
  // PNG signature.
  std::ifstream png(out / "plan.png", std::ios::binary);
  char sig[4] = {};
  png.read(sig, 4);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
}

TEST(CliPlan, OrbitFromObjectsJson) {
  const fs::path dir = fresh_dir("plan_objects");
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "objects.json");
    f << R"({"frame": "world", "objects": [{"id": "bed", "label": "bed", "center": [0, 0, 0.63],
         "yaw_rad": 0, "extent": [2.04, 2.0, 1.26], "ellipsoid": {"center": [0, 0, 0.63],
         "rotation_xyzw": [0, 0, 0, 1], "radii": [1.1, 1.05, 0.7]}}]})";
  }
  const CliRun r = run({"plan", "--objects", (dir / "objects.json").string(), "--object-id", "bed",
                        "--method", "orbit", "--out", (dir / "out").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = json::load_file((dir / "out" / "plan.json").string());
  EXPECT_EQ((*j)["method"], "orbit");
  EXPECT_DOUBLE_EQ((*j)["object"]["ellipsoid"]["radii"][0].get<double>(), 1.1);
  const CliRun missing = run({"plan", "--objects", (dir / "objects.json").string(), "--object-id",
                              "sofa", "--out", (dir / "out2").string()});
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("no object with id 'sofa' (ids: bed)"), std::string::npos) << missing.err;
}

struct BadPlan {
  std::vector<std::string> args;
  int code;
  std::string message;
};

class CliPlanErrors : public ::testing::TestWithParam<BadPlan> {};

void PrintTo(const BadPlan& b, std::ostream* os) {
  for (const auto& a : b.args) *os << " '" << a << "'";
}

TEST_P(CliPlanErrors, ClearMessageAndNothingWritten) {
  // One folder per case: ctest runs the cases in parallel.
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::replace(name.begin(), name.end(), '/', '_');
  const fs::path out = fresh_dir("plan_bad_" + name);
  std::vector<std::string> args = GetParam().args;
  args.push_back("--out");
  args.push_back(out.string());
  const CliRun r = run(args);
  EXPECT_EQ(r.code, GetParam().code) << r.err;
  EXPECT_NE(r.err.find(GetParam().message), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "an empty output folder left behind";
  for (const auto& f : files_in(out.parent_path()))
    if (f.rfind("." + out.filename().string() + ".", 0) == 0) ADD_FAILURE() << "left behind: " << f;
}

INSTANTIATE_TEST_SUITE_P(
    All, CliPlanErrors,
    ::testing::Values(
        BadPlan{{"plan", "--object", "0 0 nan 0 1 1 1"}, 2, "--object (x y z yaw l w h): value 3 'nan' is not a finite number"},
        BadPlan{{"plan", "--object", "0 0 0.5 0 1 0 1"}, 2, "--object: object extent must be positive"},
        BadPlan{{"plan", "--object", "0 0 0.5 0 1 1"}, 2, "expected 7 numbers, got 6"},
        BadPlan{{"plan"}, 2, "give exactly one of --object or --objects"},
        BadPlan{{"plan", "--object", "0 0 0.5 0 1 1 1", "--start", "0.1 0 0"}, 1, "overlaps the object"},
        BadPlan{{"plan", "--object", "0 0 0.5 0 1 1 1", "--map", "/nonexistent.bt"}, 2, "map '/nonexistent.bt' does not exist"},
        BadPlan{{"plan", "--object", "0 0 0.5 0 1 1 1", "--config", "/nonexistent.yaml"}, 2, "planner config: file '/nonexistent.yaml' does not exist"},
        BadPlan{{"plan", "--object", "0 0 0.5 0 1 1 1", "--states", "3"}, 2, "--states"},
        BadPlan{{"plan", "--object", "0 0 0.5 0 1 1 1", "--method", "spiral"}, 2, "--method"},
        BadPlan{{"plan", "--object", "0 0 0.5 0 1 1 1", "--start-joints", "1.57 0 0 0.3 0 0"}, 2,
                "--start-joints (7 joint angles, rad): expected 7 numbers, got 6"},
        BadPlan{{"plan", "--object", "0 0 0.5 0 1 1 1", "--start-joints", "1.57 0 0 0.3 0 0 9"}, 2,
                "start joints are outside the joint limits"}),
    [](const auto& p) { return "case" + std::to_string(p.index); });

// A run into a folder that holds an earlier run replaces it whole; a failed run leaves it as it
// was; a folder of other files is refused.
TEST(CliPlan, TheOutputSetIsReplacedWholeOrNotAtAll) {
  const fs::path out = fresh_dir("plan_again");
  ASSERT_EQ(run({"plan", "--object", "2 1 0.4 0.3 1.0 0.6 0.8", "--out", out.string()}).code, 0);
  { std::ofstream(out / "stale.txt") << "from an older version"; }
  const auto before = read_text_file((out / "plan.json").string());
  ASSERT_TRUE(before.is_ok());
  const CliRun failed = run({"plan", "--object", "0 0 0.5 0 1 1 1", "--start", "0.1 0 0", "--out", out.string()});
  EXPECT_EQ(failed.code, 1) << failed.err;
  EXPECT_EQ(*read_text_file((out / "plan.json").string()), *before);
  EXPECT_TRUE(fs::exists(out / "stale.txt"));
  const CliRun again = run({"plan", "--object", "3 1 0.4 0.3 1.0 0.6 0.8", "--out", out.string()});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(files_in(out), (std::vector<std::string>{".opo_output", "camera.tum", "config_used.yaml", "plan.json", "plan.png"}));
  EXPECT_NE(*read_text_file((out / "plan.json").string()), *before);
  for (const auto& f : files_in(out.parent_path()))
    if (f.rfind(".plan_again.", 0) == 0) ADD_FAILURE() << "left behind: " << f;
  const fs::path mine = fresh_dir("plan_mine");
  fs::create_directories(mine);
  { std::ofstream(mine / "notes.txt") << "mine"; }
  const CliRun refused = run({"plan", "--object", "2 1 0.4 0.3 1.0 0.6 0.8", "--out", mine.string()});
  EXPECT_EQ(refused.code, 2) << refused.err;
  EXPECT_NE(refused.err.find("not an opo run's"), std::string::npos) << refused.err;
  EXPECT_EQ(files_in(mine), (std::vector<std::string>{"notes.txt"}));
}

// A corrupt OctoMap: OctoMap's own complaint goes into opo's message, and nothing else reaches
// stderr before it.
TEST(CliPlan, ACorruptMapIsExplainedWithoutLibraryChatter) {
  const fs::path map = fresh_dir("corrupt.bt");
  { std::ofstream(map, std::ios::binary) << "not an octree at all\n"; }
  std::string chatter;
  CliRun r;
  {
    StderrCapture capture;
    r = run({"plan", "--object", "0 0 0.5 0 1 1 1", "--map", map.string(), "--out", fresh_dir("plan_corrupt").string()});
    chatter = capture.text();
  }
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("is not a readable OctoMap (.bt or .ot) (OctoMap: ERROR:"), std::string::npos) << r.err;
  EXPECT_EQ(chatter, "");
}

TEST(CliPlan, UnwritableOutputFolder) {
  const fs::path file = fresh_dir("plan_file");
  { std::ofstream(file) << "x"; }
  const CliRun r = run({"plan", "--object", "0 0 0.5 0 1 1 1", "--out", file.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("exists and is not a directory"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace opo
