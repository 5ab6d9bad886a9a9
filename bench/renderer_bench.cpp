// Embree depth + label rendering at 640x480 (Kinect intrinsics) of the AWS bed in a 6 x 5 m room.
// Run: taskset -c 0 build/bin/bench_renderer
#include <benchmark/benchmark.h>

#include "opo/core/geometry.h"
#include "opo/sim/renderer.h"

namespace {

void BM_RenderBedroom640x480(benchmark::State& state) {
  opo::Renderer r;
  auto bed = opo::load_mesh(std::string(OPO_DATASETS_DIR) + "/meshes/aws_Bed_01/aws_Bed_01_visual.DAE");
  if (!bed) {
    state.SkipWithError(bed.status().message().c_str());
    return;
  }
  r.add_mesh(bed->transformed(opo::se2_to_se3(0, 0, 0)), 1);
  r.add_mesh(opo::TriangleMesh::box({-3, -2.5, -0.01f}, {3, 2.5, 0}), 0);       // floor
  r.add_mesh(opo::TriangleMesh::box({-3, 2.5, 0}, {3, 2.6f, 2.5}), 0);           // walls
  r.add_mesh(opo::TriangleMesh::box({-3, -2.6f, 0}, {3, -2.5, 2.5}), 0);
  r.add_mesh(opo::TriangleMesh::box({3, -2.5, 0}, {3.1f, 2.5, 2.5}), 0);
  r.add_mesh(opo::TriangleMesh::box({-3.1f, -2.5, 0}, {-3, 2.5, 2.5}), 0);
  r.commit();
  const opo::PinholeCamera K;  // 640 x 480
  Eigen::Matrix3d R;
  R.col(2) = Eigen::Vector3d(0, 1, -0.3).normalized();
  R.col(0) = R.col(2).cross(Eigen::Vector3d::UnitZ()).normalized();
  R.col(1) = R.col(2).cross(R.col(0));
  const Eigen::Isometry3d T = opo::make_pose(Eigen::Vector3d(0, -2.2, 1.3), R);
  for (auto _ : state) benchmark::DoNotOptimize(r.render(K, T).depth_m.data());
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderBedroom640x480)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
