// Forward kinematics with and without Jacobians: the inner loop of every planner factor.
#include <benchmark/benchmark.h>

#include <random>

#include "opo/robot/kinematics.h"

namespace {

opo::RobotConfig random_config(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  opo::RobotConfig c;
  for (int i = 0; i < opo::kConfigDim; ++i) c[i] = u(rng);
  return c;
}

const opo::Kinematics& kinematics() {
  static const opo::Kinematics kin(
      opo::load_robot_yaml(std::string(OPO_ROBOT_CONFIG_DIR) + "/wam_diffdrive.yaml").value());
  return kin;
}

void BM_CameraPose(benchmark::State& state) {
  std::mt19937 rng(1);
  const auto c = random_config(rng);
  for (auto _ : state) benchmark::DoNotOptimize(kinematics().camera_pose(c));
}
BENCHMARK(BM_CameraPose);

void BM_FullKinematicsWithJacobians(benchmark::State& state) {
  std::mt19937 rng(1);
  const auto c = random_config(rng);
  opo::KinematicState s;
  for (auto _ : state) {
    kinematics().compute(c, true, &s);
    benchmark::DoNotOptimize(s.J_camera.data());
  }
}
BENCHMARK(BM_FullKinematicsWithJacobians);

}  // namespace

BENCHMARK_MAIN();
