// The 240-state whole-body plan on the bedroom bed (2.04 x 2.00 x 1.26 m) and a
// 5 x 2.6 x 2.2 m SUV, analytic vs numeric (central-difference) Jacobians, in one run.
// Run: taskset -c 0 build/bin/bench_planner --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <memory>

#include "opo/planning/planner.h"

namespace {

std::shared_ptr<const opo::Kinematics> kinematics() {
  static auto kin = std::make_shared<const opo::Kinematics>(
      opo::load_robot_yaml(std::string(OPO_ROBOT_CONFIG_DIR) + "/wam_diffdrive.yaml").value());
  return kin;
}

opo::PlanRequest request(double l, double w, double h) {
  opo::GravityBox box;
  box.center = {0.0, 0.0, 0.5 * h};
  box.extent = {l, w, h};
  opo::PlanRequest req;
  req.target = opo::ObservationTarget::from_box(box);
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

BENCHMARK(BM_PlanBed_Analytic)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanBed_Numeric)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanSuv_Analytic)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PlanSuv_Numeric)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
