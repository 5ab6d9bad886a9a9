// SIGKILL at random moments of opo plan, opo map and opo sim (the real binary, OPO_BINARY): the
// output folder then holds either the previous run's set or the complete new one, nothing in
// between, and nothing else: the killed run's hidden staging folder is removed by its
// watchdog (OutputSet) within kWatchdogTimeoutS.
#include <gtest/gtest.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace opo {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kKillsPerCommand = 20;        // SIGKILLs at random moments, per command
constexpr double kWatchdogTimeoutS = 10.0;  // the watchdog removes a killed run's staging asynchronously

// The names beside the output folder once the watchdog has had up to kWatchdogTimeoutS.
std::vector<std::string> beside_output(const fs::path& parent) {
  const auto end = Clock::now() + std::chrono::duration<double>(kWatchdogTimeoutS);
  while (true) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(parent)) names.push_back(e.path().filename().string());
    if ((names.size() == 1 && names[0] == "out") || Clock::now() > end) return names;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// Every regular file under dir (relative path -> contents).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    out[fs::relative(e.path(), dir).string()] = std::string((std::istreambuf_iterator<char>(in)), {});
  }
  return out;
}

std::vector<std::string> file_names(const std::map<std::string, std::string>& s) {
  std::vector<std::string> names;
  for (const auto& [k, v] : s) names.push_back(k);
  return names;
}

// Runs the binary; with kill_after_s >= 0, SIGKILLs it then. Returns the exit code (-1: killed).
int run_opo(const std::vector<std::string>& args, double kill_after_s) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string bin = OPO_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 1);
    ::dup2(devnull, 2);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  if (kill_after_s >= 0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(kill_after_s));
    ::kill(pid, SIGKILL);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Kills `kills` runs of new_args at random moments of a full run's duration; after each,
// out holds the old set or the whole new one. The key file (the same for the same run: no
// timings in it) tells the two apart.
void kill_at_random_moments(const std::string& name, const std::vector<std::string>& old_args,
                            const std::vector<std::string>& new_args, const std::string& key_file, int kills) {
  const fs::path parent = fs::path(::testing::TempDir()) / ("opo_kill_" + name);
  fs::remove_all(parent);
  fs::create_directories(parent);
  const fs::path out = parent / "out";
  auto with_out = [&](std::vector<std::string> a) {
    a.push_back("--out");
    a.push_back(out.string());
    return a;
  };
  // The complete new set, and how long a run takes.
  const auto t0 = Clock::now();
  ASSERT_EQ(run_opo(with_out(new_args), -1), 0);
  const double full_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const auto new_set = snapshot(out);
  ASSERT_TRUE(new_set.count(key_file)) << key_file;
  ASSERT_EQ(run_opo(with_out(old_args), -1), 0);
  const auto old_set = snapshot(out);
  ASSERT_TRUE(old_set.at(key_file) != new_set.at(key_file)) << "the two runs must be told apart";
  ASSERT_TRUE(snapshot(out).at(key_file) == old_set.at(key_file)) << key_file << " must be the same for the same run";

  // Half the kills anywhere in the run, half around its end (the write phase and the commit).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> anywhere(0.0, full_s), late(0.8 * full_s, 1.05 * full_s);
  int saw_old = 0, saw_new = 0;
  bool is_old = true;
  for (int k = 0; k < kills; ++k) {
    if (!is_old) {
      ASSERT_EQ(run_opo(with_out(old_args), -1), 0);  // back to the old set
    }
    const double at = k % 2 == 0 ? anywhere(rng) : late(rng);
    run_opo(with_out(new_args), at);
    const auto now = snapshot(out);
    ASSERT_TRUE(now.count(key_file)) << name << ": no " << key_file << " after a kill at " << at << " s";
    is_old = now.at(key_file) == old_set.at(key_file);
    if (is_old) {
      EXPECT_EQ(file_names(now), file_names(old_set)) << name << ": a mixed set after a kill at " << at << " s";
      ++saw_old;
    } else {
      EXPECT_TRUE(now.at(key_file) == new_set.at(key_file)) << name << ": neither set's " << key_file << " after a kill at " << at << " s";
      EXPECT_EQ(file_names(now), file_names(new_set)) << name << ": an incomplete new set after a kill at " << at << " s";
      ++saw_new;
    }
    for (const std::string& f : beside_output(parent))
      EXPECT_EQ(f, "out") << name << ": left beside the output after a kill at " << at << " s";
  }
  // The next complete run leaves nothing but its folder.
  ASSERT_EQ(run_opo(with_out(new_args), -1), 0);
  for (const auto& e : fs::directory_iterator(parent)) EXPECT_EQ(e.path().filename().string(), "out") << name;
  EXPECT_GT(saw_old, 0) << name << ": no kill landed before the commit";
  ::testing::Test::RecordProperty(name + "_kills", std::to_string(kills) + " kills: " + std::to_string(saw_old) + " left the previous set, " +
                                      std::to_string(saw_new) + " the new one");
  fs::remove_all(parent);
}

TEST(CliKill, PlanLeavesThePreviousOrTheCompleteNewSet) {
  kill_at_random_moments("plan", {"plan", "--object", "2 1 0.4 0.3 1.0 0.6 0.8"},
                         {"plan", "--object", "3 1 0.4 0.3 1.2 0.6 0.8"}, "camera.tum", kKillsPerCommand);
}

TEST(CliKill, MapLeavesThePreviousOrTheCompleteNewSet) {
  const std::string cabinet = std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet";
  kill_at_random_moments("map", {"map", "--dataset", cabinet, "--use-groundtruth-poses", "--resolution", "0.05"},
                         {"map", "--dataset", cabinet, "--use-groundtruth-poses", "--resolution", "0.06"},
                         "config_used.yaml", kKillsPerCommand);
}

TEST(CliKill, RunLeavesThePreviousOrTheCompleteNewSet) {
  const std::string cabinet = std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet";
  const fs::path dir = fs::path(::testing::TempDir()) / ("opo_kill_run_cfg_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "old.yaml") << "run:\n  max_plans: 9\n";
  std::ofstream(dir / "new.yaml") << "run:\n  max_plans: 10\n";
  kill_at_random_moments(
      "run", {"run", "--dataset", cabinet, "--use-groundtruth-poses", "--config", (dir / "old.yaml").string()},
      {"run", "--dataset", cabinet, "--use-groundtruth-poses", "--config", (dir / "new.yaml").string()},
      "config_used.yaml", kKillsPerCommand);
  fs::remove_all(dir);
}

TEST(CliKill, SimLeavesThePreviousOrTheCompleteNewSet) {
  const fs::path scene = fs::path(::testing::TempDir()) / ("opo_kill_scene_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(scene) << "name: small\nroom: {min: [-3.5, -3.5], max: [3.5, 3.5], wall_height_m: 2.5}\nobjects:\n"
                       << "  - {id: stand, label: nightstand, mesh: " << OPO_DATASETS_DIR
                       << "/meshes/aws_NightStand_01/aws_NightStand_01_visual.DAE, xyz: [0.0, 0.0, 0.0], yaw_rad: 0.4}\n"
                       << "robot: {config: " << OPO_SOURCE_DIR
                       << "/robot/config/wam_diffdrive.yaml, start: [-2.6, -0.8, 0.0], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}\n";
  kill_at_random_moments(
      "sim", {"sim", "--scene", scene.string(), "--method", "opo", "--fidelity", "quick", "--frame-rate", "5"},
      {"sim", "--scene", scene.string(), "--method", "opo", "--fidelity", "quick", "--frame-rate", "4"},
      "opo/config_used.yaml", kKillsPerCommand);
}

}  // namespace
}  // namespace opo
