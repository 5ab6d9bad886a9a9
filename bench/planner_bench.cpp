// The 240-state whole-body plan on the bedroom bed (2.04 x 2.00 x 1.26 m), a 5 x 2.6 x 2.2 m
// SUV and a 0.5 x 0.5 x 0.9 m chair, analytic vs numeric (central-difference) Jacobians, in one
// run; each from the default start on its loop and from an off-loop start (the robot at the
// origin, the object 3-6 m away: the approach's path search and the whole planning call timed).
// Run: taskset -c 0 build/bin/bench_planner --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <memory>

#include "opo/planning/planner.h"

namespace {

std::shared_ptr<const opo::Kinematics> kinematics() {
  static auto kin = std::make_shared<const opo::Kinematics>(
      opo::load_robot_yaml(std::string(OPO_ROBOT_CONFIG_DIR) + "/wam_diffdrive.yaml").value());
  return kin;
}

opo::PlanRequest request(double l, double w, double h, double x = 0.0, double y = 0.0, bool off_loop = false) {
  opo::GravityBox box;
  box.center = {x, y, 0.5 * h};
  box.extent = {l, w, h};
  opo::PlanRequest req;
  req.target = opo::ObservationTarget::from_box(box);
  if (off_loop) req.start_pose = Eigen::Vector3d::Zero();
  return req;
}

void run(benchmark::State& state, const opo::PlanRequest& req, opo::JacobianMode mode) {
  opo::PlannerConfig cfg;
  cfg.jacobians = mode;
  int iterations = 0;
  for (auto _ : state) {
    auto plan = opo::plan_observation(kinematics(), req, cfg, opo::PlanMethod::kOpo);
    if (!plan) {
      state.SkipWithError(plan.status().message().c_str());
      return;
    }
    iterations = plan->solver.iterations;
    benchmark::DoNotOptimize(plan->trajectory.states.data());
  }
  state.counters["lm_iterations"] = iterations;
  state.counters["states"] = cfg.num_states;
}

void BM_PlanBed_Analytic(benchmark::State& s) { run(s, request(2.04, 2.00, 1.26), opo::JacobianMode::kAnalytic); }
void BM_PlanBed_Numeric(benchmark::State& s) { run(s, request(2.04, 2.00, 1.26), opo::JacobianMode::kNumeric); }
void BM_PlanSuv_Analytic(benchmark::State& s) { run(s, request(5.0, 2.6, 2.2), opo::JacobianMode::kAnalytic); }
void BM_PlanSuv_Numeric(benchmark::State& s) { run(s, request(5.0, 2.6, 2.2), opo::JacobianMode::kNumeric); }

// Off-loop starts (opo plan --start "0 0 0"): the SUV and chair of the planner issue, the bed 3 m away.
void BM_PlanBedOffLoop_Analytic(benchmark::State& s) { run(s, request(2.04, 2.00, 1.26, 3.5, 0.0, true), opo::JacobianMode::kAnalytic); }
void BM_PlanBedOffLoop_Numeric(benchmark::State& s) { run(s, request(2.04, 2.00, 1.26, 3.5, 0.0, true), opo::JacobianMode::kNumeric); }
void BM_PlanSuvOffLoop_Analytic(benchmark::State& s) { run(s, request(5.0, 2.6, 2.2, 6.0, 0.0, true), opo::JacobianMode::kAnalytic); }
void BM_PlanSuvOffLoop_Numeric(benchmark::State& s) { run(s, request(5.0, 2.6, 2.2, 6.0, 0.0, true), opo::JacobianMode::kNumeric); }
void BM_PlanChairOffLoop_Analytic(benchmark::State& s) { run(s, request(0.5, 0.5, 0.9, 2.0, 1.0, true), opo::JacobianMode::kAnalytic); }
void BM_PlanChairOffLoop_Numeric(benchmark::State& s) { run(s, request(0.5, 0.5, 0.9, 2.0, 1.0, true), opo::JacobianMode::kNumeric); }

BENCHMARK(BM_PlanBed_Analytic)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanBed_Numeric)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanSuv_Analytic)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanSuv_Numeric)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanBedOffLoop_Analytic)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanBedOffLoop_Numeric)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanSuvOffLoop_Analytic)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanSuvOffLoop_Numeric)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanChairOffLoop_Analytic)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanChairOffLoop_Numeric)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
