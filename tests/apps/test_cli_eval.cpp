// `opo eval` end to end on two small scenes at the quick fidelity: the batch folder, resuming
// after a killed run, sharding and merging, and bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include "opo/apps/cli.h"
#include "opo/core/json.h"
#include "opo/eval/batch_summary.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

fs::path temp(const std::string& name) {
  return fs::path(::testing::TempDir()) / ("opo_eval_" + std::to_string(::getpid()) + "_" + name);
}

// Two one-object rooms (a nightstand, a chair), written once per test process.
std::string scenes() {
  static const std::string list = [] {
    const std::string robot = std::string(OPO_SOURCE_DIR) + "/robot/config/wam_diffdrive.yaml";
    const std::string meshes = std::string(OPO_DATASETS_DIR) + "/meshes/";
    const fs::path a = temp("stand.yaml"), b = temp("chair.yaml");
    std::ofstream(a) << "name: stand\nroom: {min: [-3.5, -3.5], max: [3.5, 3.5], wall_height_m: 2.5}\nobjects:\n"
                     << "  - {id: stand, label: nightstand, mesh: " << meshes
                     << "aws_NightStand_01/aws_NightStand_01_visual.DAE, xyz: [0.0, 0.0, 0.0], yaw_rad: 0.4}\n"
                     << "robot: {config: " << robot << ", start: [-2.6, -0.8, 0.0], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}\n";
    std::ofstream(b) << "name: chair\nroom: {min: [-3.0, -4.0], max: [4.0, 3.0], wall_height_m: 2.5}\nobjects:\n"
                     << "  - {id: chair, label: chair, mesh: " << meshes
                     << "aws_ChairA_01/aws_ChairA_01_visual.DAE, xyz: [0.5, 0.0, 0.0], yaw_rad: -0.9}\n"
                     << "robot: {config: " << robot << ", start: [-2.0, 1.0, 0.0], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}\n";
    return a.string() + "," + b.string();
  }();
  return list;
}

int eval(std::vector<std::string> args, std::string* err_text = nullptr) {
  args.insert(args.begin(), "eval");
  std::ostringstream o, e;
  const int rc = apps::run_cli(args, o, e);
  if (err_text) *err_text = e.str();
  return rc;
}

// summary.json without what depends on the wall clock (planning time, so motion time too).
json::Json comparable(json::Json j) {
  j.erase("runs_wall_time_s");
  for (auto& [method, means] : j["method_means"].items()) means.erase("motion_time_s");
  json::Json paired = json::Json::array();
  for (const auto& p : j["paired"])
    if (p["metric"] != "motion_time_s") paired.push_back(p);
  j["paired"] = paired;
  json::Json contact_free = json::Json::array();
  for (const auto& p : j["paired_contact_free"])
    if (p["metric"] != "motion_time_s") contact_free.push_back(p);
  j["paired_contact_free"] = contact_free;
  for (auto& sc : j["scenes"])
    for (const char* k : {"ours", "orbit", "diff"}) sc[k].erase("motion_time_s");
  return j;
}

json::Json load(const fs::path& p) {
  auto j = json::load_file(p.string());
  EXPECT_TRUE(j.is_ok()) << j.status().message();
  return j.is_ok() ? *j : json::Json();
}

std::string file_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

TEST(CliEval, BatchResumesAfterAKilledRunAndShardsMergeToTheSameSummary) {
  const fs::path whole = temp("whole");
  fs::remove_all(whole);
  std::string err;
  ASSERT_EQ(eval({"--scenes", scenes(), "--fidelity", "quick", "--jobs", "2", "--out", whole.string()}, &err), 0) << err;
  EXPECT_NE(err.find("4 runs, 0 already finished, 4 to run on 2 threads (FIDELITY quick)"), std::string::npos) << err;
  EXPECT_NE(err.find("[4/4]"), std::string::npos) << err;  // progress with runs done and left
  EXPECT_NE(err.find("ETA"), std::string::npos) << err;
  for (const char* f : {"batch.json", "config_used.yaml", "summary.json", "summary.md", "summary.png"})
    EXPECT_TRUE(fs::is_regular_file(whole / f)) << f;
  const json::Json s = load(whole / "summary.json");
  EXPECT_EQ(s["fidelity"], "quick");
  EXPECT_EQ(s["finished"], 4);
  EXPECT_EQ(s["failed"], 0);
  ASSERT_EQ(s["scenes"].size(), 2u);
  ASSERT_EQ(s["paired"].size(), eval_metrics().size());
  EXPECT_EQ(s["paired"][0]["metric"], "mean_size_iou");
  EXPECT_EQ(s["paired"][0]["scenes"], 2);
  EXPECT_TRUE(s["paired"][0]["ci95"][0].is_number());
  EXPECT_NE(file_text(whole / "summary.md").find("**Fidelity: quick.**"), std::string::npos);
  // Run folders are named by the scene file's name, seed and method.
  const std::string stand = fs::path(scenes().substr(0, scenes().find(','))).stem().string();
  const std::string chair = fs::path(scenes().substr(scenes().find(',') + 1)).stem().string();
  const fs::path run = whole / "runs" / (stand + "_seed1_opo");
  for (const char* f : {"run.json", "metrics.json", "objects.json", "frames.csv", "config_used.yaml", "map.png"})
    EXPECT_TRUE(fs::is_regular_file(run / f)) << run / f;
  EXPECT_EQ(load(run / "metrics.json")["fidelity"], "quick");

  // A killed batch: one run's folder never renamed into place, one run's record torn. Rerunning
  // runs exactly those two and leaves no partial folder.
  const std::string chair_orbit = chair + "_seed1_orbit";
  fs::rename(run, whole / "runs" / (".partial-" + run.filename().string()));
  std::ofstream(whole / "runs" / chair_orbit / "run.json") << "{\"scene\": ";
  const auto kept = fs::last_write_time(whole / "runs" / (stand + "_seed1_orbit") / "run.json");
  ASSERT_EQ(eval({"--scenes", scenes(), "--fidelity", "quick", "--jobs", "2", "--out", whole.string()}, &err), 0) << err;
  EXPECT_NE(err.find("4 runs, 2 already finished, 2 to run"), std::string::npos) << err;
  EXPECT_EQ(fs::last_write_time(whole / "runs" / (stand + "_seed1_orbit") / "run.json"), kept);
  for (const auto& e : fs::directory_iterator(whole / "runs"))
    EXPECT_NE(e.path().filename().string().rfind(".partial-", 0), 0u) << e.path();
  EXPECT_EQ(comparable(load(whole / "summary.json")), comparable(s));
  // Finished: nothing to run.
  ASSERT_EQ(eval({"--scenes", scenes(), "--fidelity", "quick", "--out", whole.string()}, &err), 0) << err;
  EXPECT_NE(err.find("4 already finished, 0 to run"), std::string::npos) << err;

  // Shards 1/2 and 2/2 apart, merged: the unsharded summary.
  const fs::path s1 = temp("shard1"), s2 = temp("shard2"), merged = temp("merged");
  for (const fs::path& p : {s1, s2, merged}) fs::remove_all(p);
  ASSERT_EQ(eval({"--scenes", scenes(), "--fidelity", "quick", "--shard", "1/2", "--jobs", "1", "--out", s1.string()}, &err), 0)
      << err;
  EXPECT_NE(err.find("2 runs in shard 1/2"), std::string::npos) << err;
  ASSERT_EQ(eval({"--scenes", scenes(), "--fidelity", "quick", "--shard", "2/2", "--jobs", "1", "--out", s2.string()}, &err), 0)
      << err;
  ASSERT_EQ(eval({"merge", s1.string(), s2.string(), "--out", merged.string()}, &err), 0) << err;
  EXPECT_EQ(comparable(load(merged / "summary.json")), comparable(s));
  // A shard alone pairs nothing across methods it did not run, and says what is not run there.
  EXPECT_EQ(load(s1 / "summary.json")["jobs"], 2);
  // opo eval compare: the same runs before and after change nothing; a batch without the
  // method's runs pairs nothing and is an error.
  const fs::path table = temp("compare.md");
  fs::remove(table);
  ASSERT_EQ(eval({"compare", whole.string(), merged.string(), "--method", "opo", "--out", table.string()}, &err), 0) << err;
  const std::string md = file_text(table);
  EXPECT_NE(md.find("2 runs of opo finished in both batches"), std::string::npos) << md;
  EXPECT_NE(md.find("| size IoU | higher |"), std::string::npos) << md;
  EXPECT_NE(md.find("+0.000 [+0.000, +0.000]"), std::string::npos) << md;

  // Merging folders of different batches, or resuming into one with another config, is refused.
  const fs::path other = temp("other");
  fs::remove_all(other);
  ASSERT_EQ(eval({"--scenes", scenes(), "--fidelity", "quick", "--methods", "orbit", "--shard", "1/4", "--out", other.string()},
                 &err),
            0)
      << err;
  EXPECT_EQ(eval({"merge", s1.string(), other.string(), "--out", temp("bad_merge").string()}, &err), 2);
  EXPECT_NE(err.find("different batch"), std::string::npos) << err;
  EXPECT_EQ(eval({"compare", whole.string(), other.string()}, &err), 2);
  EXPECT_NE(err.find("no run of opo finished in both"), std::string::npos) << err;
  EXPECT_EQ(eval({"--scenes", scenes(), "--out", whole.string()}, &err), 2);  // full fidelity into a quick batch
  EXPECT_NE(err.find("another configuration"), std::string::npos) << err;
}

TEST(CliEval, BadInputIsAUsageErrorBeforeAnythingRuns) {
  const fs::path out = temp("bad");
  fs::remove_all(out);
  std::string err;
  EXPECT_EQ(eval({"--scenes", "bedroom,no_such_scene", "--out", out.string()}, &err), 2);
  EXPECT_NE(err.find("no_such_scene"), std::string::npos) << err;
  EXPECT_EQ(eval({"--scenes", "generated:3-1", "--out", out.string()}, &err), 2);
  EXPECT_NE(err.find("generated:3-1"), std::string::npos) << err;
  EXPECT_EQ(eval({"--scenes", "bedroom", "--seeds", "1,x", "--out", out.string()}, &err), 2);
  EXPECT_NE(err.find("--seeds"), std::string::npos) << err;
  EXPECT_EQ(eval({"--scenes", "bedroom", "--methods", "spiral", "--out", out.string()}, &err), 2);
  EXPECT_EQ(eval({"--scenes", "bedroom", "--shard", "3/2", "--out", out.string()}, &err), 2);
  EXPECT_NE(err.find("--shard"), std::string::npos) << err;
  EXPECT_EQ(eval({"--scenes", "bedroom"}, &err), 2);
  EXPECT_EQ(eval({"merge", temp("nothing_here").string(), "--out", temp("m").string()}, &err), 2);
  EXPECT_NE(err.find("not a batch folder"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));  // nothing created
}

}  // namespace
}  // namespace opo
