#include "opo/apps/cli.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "opo/core/json.h"

namespace opo {
namespace {

struct CliRun {
  int code;
  std::string out;
  std::string err;
};

CliRun run(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = apps::run_cli(args, out, err);
  return {code, out.str(), err.str()};
}

TEST(Cli, FkPrintsJsonWithFramesAndSpheres) {
  const CliRun r = run({"fk", "--base", "1 2 0.5", "--joints", "1.59 0 0 0.17 0 0 0"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = json::parse(r.out, "stdout");
  ASSERT_TRUE(j.is_ok()) << r.out;
  EXPECT_EQ((*j)["frames"].size(), 8u);
  EXPECT_EQ((*j)["T_world_camera"].size(), 4u);
  EXPECT_EQ((*j)["T_world_camera"][3][3].get<double>(), 1.0);
  EXPECT_EQ((*j)["spheres"].size(), 14u);
  EXPECT_EQ((*j)["spheres"][0]["frame"].get<int>(), 1);
  EXPECT_EQ((*j)["spheres"][13]["frame"].get<std::string>(), "chassis");
  // Chassis at (1, 2): the arm base frame's translation.
  EXPECT_DOUBLE_EQ((*j)["frames"][0][0][3].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ((*j)["frames"][0][1][3].get<double>(), 2.0);
}

TEST(Cli, ProjectReferenceSphere) {
  const CliRun r = run({"project", "--intrinsics", "525 525 320 240", "--camera",
                        "0 0 -5 0 0 0 1", "--ellipsoid", "0 0 0 0 0 0 1 1 1 1"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = json::parse(r.out, "stdout");
  ASSERT_TRUE(j.is_ok());
  EXPECT_EQ((*j)["status"], "ok");
  EXPECT_NEAR((*j)["bbox"][0].get<double>(), 212.835, 1e-3);
  EXPECT_NEAR((*j)["bbox"][3].get<double>(), 347.165, 1e-3);
}

TEST(Cli, ProjectFailureStatesHaveNoBbox) {
  const CliRun behind = run({"project", "--intrinsics", "525 525 320 240", "--camera",
                             "0 0 5 0 0 0 1", "--ellipsoid", "0 0 0 0 0 0 1 1 1 1"});
  ASSERT_EQ(behind.code, 0);
  auto j = json::parse(behind.out, "stdout");
  EXPECT_EQ((*j)["status"], "behind");
  EXPECT_FALSE(j->contains("bbox"));
  const CliRun inside = run({"project", "--intrinsics", "525 525 320 240", "--camera",
                             "0 0 0.5 0 0 0 1", "--ellipsoid", "0 0 0 0 0 0 1 1 1 1"});
  EXPECT_EQ((*json::parse(inside.out, "stdout"))["status"], "inside");
  const CliRun crossing = run({"project", "--intrinsics", "525 525 320 240", "--camera",
                               "1.2 0 -0.3 0 0 0 1", "--ellipsoid", "0 0 0 0 0 0 1 1 1 1"});
  EXPECT_EQ((*json::parse(crossing.out, "stdout"))["status"], "not_ellipse");
}

struct BadArgs {
  std::vector<std::string> args;
  std::string expected_message;
};

void PrintTo(const BadArgs& b, std::ostream* os) {
  *os << "opo";
  for (const auto& a : b.args) *os << " '" << a << "'";
}

class CliBadArgs : public ::testing::TestWithParam<BadArgs> {};

TEST_P(CliBadArgs, ExitTwoWithOneLineMessage) {
  const CliRun r = run(GetParam().args);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find(GetParam().expected_message), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

INSTANTIATE_TEST_SUITE_P(
    All, CliBadArgs,
    ::testing::Values(
        BadArgs{{"fk", "--joints", "0 0 nan 0 0 0 0"}, "--joints (q1 ... q7): value 3 'nan' is not a finite number"},
        BadArgs{{"fk", "--joints", "0 0 0"}, "expected 7 numbers, got 3"},
        BadArgs{{"fk", "--base", "0 x 0"}, "--base (x y yaw): value 2 'x' is not a number"},
        BadArgs{{"fk", "--robot", "/nonexistent.yaml"}, "/nonexistent.yaml' does not exist"},
        BadArgs{{"fk", "--bogus"}, "bogus"},
        BadArgs{{"project", "--intrinsics", "525 525 320 240", "--camera", "0 0 -5 0 0 0 0",
                 "--ellipsoid", "0 0 0 0 0 0 1 1 1 1"}, "--camera: quaternion (0, 0, 0, 0) has zero norm"},
        BadArgs{{"project", "--intrinsics", "525 525 320 240", "--camera", "0 0 -5 0 0 0 1",
                 "--ellipsoid", "0 0 0 0 0 0 1 1 0 1"}, "--ellipsoid: radii a b c must be positive"},
        BadArgs{{"project", "--intrinsics", "0 525 320 240", "--camera", "0 0 -5 0 0 0 1",
                 "--ellipsoid", "0 0 0 0 0 0 1 1 1 1"}, "--intrinsics: focal lengths must be positive"},
        BadArgs{{"project", "--camera", "0 0 -5 0 0 0 1", "--ellipsoid", "0 0 0 0 0 0 1 1 1 1"},
                "--intrinsics is required"},
        BadArgs{{}, "A subcommand is required"},
        BadArgs{{"map", "--dataset", "d", "--out", "o", "--resolution", "nan"}, "--resolution: expected a finite number in [0.01, 1], got 'nan'"},
        BadArgs{{"map", "--dataset", "d", "--out", "o", "--depth-scale", "-3"}, "--depth-scale: expected a finite number > 0, got '-3'"},
        BadArgs{{"sim", "--scene", "bedroom", "--seed", "-1"}, "--seed: expected a whole number >= 0 (at most 19 digits), got '-1'"},
        BadArgs{{"--log-level", "loud", "fk"}, "--log-level: unknown level 'loud'"}),
    [](const ::testing::TestParamInfo<BadArgs>& p) { return "case" + std::to_string(p.index); });

TEST(Cli, MalformedRobotYamlIsExitTwo) {
  const std::string path = ::testing::TempDir() + "/bad_robot.yaml";
  {
    std::ofstream f(path);
    f << "name: x\nchassis: {type: diff_drive}\n";
  }
  const CliRun r = run({"fk", "--robot", path});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad_robot.yaml:2:"), std::string::npos) << r.err;
}

TEST(Cli, AMistypedCommandIsNamedWithASuggestion) {
  const auto r = run({"plna", "--object", "0 0 0.5 0 1 1 1"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown command 'plna' (did you mean 'plan'?)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the commands are"), std::string::npos) << r.err;
  const auto far = run({"frobnicate"});
  EXPECT_EQ(far.code, 2);
  EXPECT_NE(far.err.find("unknown command 'frobnicate';"), std::string::npos) << far.err;
  EXPECT_NE(run({}).err.find("A subcommand is required"), std::string::npos);
}

TEST(Cli, AnOversizedRobotYamlIsRefusedUnread) {
  namespace fs = std::filesystem;
  const fs::path big = fs::path(::testing::TempDir()) / "opo_big_robot.yaml";
  {
    std::ofstream f(big);
    const std::string line = "# " + std::string(1022, 'x') + "\n";
    for (int i = 0; i < 33 * 1024; ++i) f << line;  // 33 MiB
  }
  const auto r = run({"plan", "--robot", big.string(), "--object", "0 0 0.5 0 1 1 1", "--out",
                      (fs::path(::testing::TempDir()) / "opo_big_out").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("opo reads text files of at most 32 MiB"), std::string::npos) << r.err;
  fs::remove(big);
}

TEST(Cli, HelpExitsZero) {
  EXPECT_EQ(run({"--help"}).code, 0);
  EXPECT_EQ(run({"fk", "--help"}).code, 0);
  EXPECT_EQ(run({"project", "--help"}).code, 0);
}

}  // namespace
}  // namespace opo
