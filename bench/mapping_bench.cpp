// On the real 640x480 cabinet frames at 5 cm: the whole mapping step, opo's discretized OctoMap
// insertion alone, and the reference cost of stock octomap insertPointCloud (no discretization)
// on the raw cloud of the same frames, in the same run; and the object box's yaw from the
// cabinet's fused SDF, from its faces' normals against the smallest-footprint search.
// Run: taskset -c 0 build/bin/bench_mapping
#include <benchmark/benchmark.h>

#include <octomap/OcTree.h>

#include <cstdlib>

#include "opo/datasets/tum.h"
#include "opo/mapping/object_map.h"
#include "opo/mapping/object_sdf.h"
#include "opo/mapping/occupancy_map.h"

namespace {

struct Frames {
  opo::TumDataset ds;
  std::vector<opo::RgbdFrame> rgbd;
  std::vector<opo::PointCloud> clouds;
  std::vector<Eigen::Isometry3d> poses;
};

const Frames& frames() {
  static const Frames f = [] {
    Frames out;
    out.ds = opo::open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet").value();
    for (std::size_t i = 0; i < out.ds.frames.size(); i += 4) {
      const opo::RgbdFrame fr = opo::load_tum_frame(out.ds, i).value();
      out.clouds.push_back(opo::depth_to_cloud(fr, out.ds.intrinsics));
      out.poses.push_back(*fr.T_world_camera);
      out.rgbd.push_back(fr);
    }
    return out;
  }();
  return f;
}

// opo's OccupancyMap insertion (discretized, lazy inner-node updates), full resolution.
void run(benchmark::State& state, bool discretize) {
  const Frames& f = frames();
  opo::OccupancyMapConfig cfg;
  cfg.discretize = discretize;
  std::size_t k = 0;
  auto map = std::make_unique<opo::OccupancyMap>(cfg);
  for (auto _ : state) {
    map->insert(f.clouds[k % f.clouds.size()], f.poses[k % f.clouds.size()]);
    if (++k % f.clouds.size() == 0) {
      state.PauseTiming();
      map = std::make_unique<opo::OccupancyMap>(cfg);  // keep the map's growth comparable
      state.ResumeTiming();
    }
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

// The whole mapping step of `opo map` (decoded frame in memory): depth -> cloud, OctoMap
// (pixel stride 2, as opo map), detection-guided object extraction, association, SDF fusion.
void BM_MappingStep(benchmark::State& state) {
  const Frames& f = frames();
  opo::OccupancyMapConfig occ_cfg;
  occ_cfg.pixel_stride = 2;
  opo::ObjectMapConfig obj_cfg;
  obj_cfg.detections_only = true;
  auto occ = std::make_unique<opo::OccupancyMap>(occ_cfg);
  auto objects = std::make_unique<opo::ObjectMap>(obj_cfg);
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ % f.rgbd.size();
    const opo::PointCloud cloud = opo::depth_to_cloud(f.rgbd[i], f.ds.intrinsics);
    occ->insert(cloud, f.poses[i]);
    for (const auto& fo : opo::extract_frame_objects(f.rgbd[i], f.ds.intrinsics, f.poses[i], obj_cfg))
      objects->integrate(fo, &f.rgbd[i], &f.ds.intrinsics, &f.poses[i]);
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MappingStep)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// The cabinet's SDF fused from the frames above (ground-truth poses), the object seen most.
const opo::ObjectSdf& cabinet_sdf() {
  static const std::shared_ptr<opo::ObjectSdf> sdf = [] {
    const Frames& f = frames();
    opo::ObjectMapConfig cfg;
    cfg.detections_only = true;
    opo::ObjectMap objects(cfg);
    for (std::size_t i = 0; i < f.rgbd.size(); ++i)
      for (const auto& fo : opo::extract_frame_objects(f.rgbd[i], f.ds.intrinsics, f.poses[i], cfg))
        objects.integrate(fo, &f.rgbd[i], &f.ds.intrinsics, &f.poses[i]);
    std::shared_ptr<opo::ObjectSdf> best;
    int most = -1;
    for (const auto& o : objects.objects())
      if (o.sdf && o.n_observations > most) {
        most = o.n_observations;
        best = o.sdf;
      }
    if (!best) std::abort();
    return best;
  }();
  return *sdf;
}

// The box of the SDF's zero level set with the yaw of its faces (normals of every stride-th
// surface voxel, histogram peak, extents at that yaw): ObjectSdf::fit's box.
void BM_SdfBox_FacesYaw(benchmark::State& state) {
  const opo::ObjectSdf& sdf = cabinet_sdf();
  for (auto _ : state) {
    const std::vector<Eigen::Vector3f> pts = sdf.surface_points();
    const opo::NormalYaw faces = opo::dominant_normal_yaw(sdf.surface_normals(static_cast<int>(pts.size() / 4000) + 1));
    benchmark::DoNotOptimize(opo::fit_gravity_box_at_yaw(pts, faces.yaw_rad));
  }
  state.counters["surface_voxels"] = double(sdf.surface_points().size());
}
BENCHMARK(BM_SdfBox_FacesYaw)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Reference: the same box with the yaw minimising the footprint (coarse-to-fine search).
void BM_SdfBox_FootprintYaw(benchmark::State& state) {
  const opo::ObjectSdf& sdf = cabinet_sdf();
  for (auto _ : state) benchmark::DoNotOptimize(opo::fit_gravity_box(sdf.surface_points()));
}
BENCHMARK(BM_SdfBox_FootprintYaw)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_Insert_Discretized(benchmark::State& s) { run(s, true); }

// The reference: stock OcTree::insertPointCloud with its default arguments (no discretization,
// inner nodes updated every call) on the raw cloud of the same frames.
void BM_Insert_StockInsertPointCloud(benchmark::State& state) {
  const Frames& f = frames();
  std::vector<octomap::Pointcloud> raw(f.clouds.size());
  for (std::size_t i = 0; i < f.clouds.size(); ++i) {
    const Eigen::Matrix3f R = f.poses[i].linear().cast<float>();
    const Eigen::Vector3f t = f.poses[i].translation().cast<float>();
    for (const auto& p : f.clouds[i].points) {
      if (!p.allFinite()) continue;
      const Eigen::Vector3f w = R * p + t;
      raw[i].push_back(w.x(), w.y(), w.z());
    }
  }
  auto tree = std::make_unique<octomap::OcTree>(0.05);
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ % raw.size();
    const Eigen::Vector3d o = f.poses[i].translation();
    tree->insertPointCloud(raw[i], octomap::point3d(o.x(), o.y(), o.z()), 5.0);
    if (k % raw.size() == 0) {
      state.PauseTiming();
      tree = std::make_unique<octomap::OcTree>(0.05);
      state.ResumeTiming();
    }
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Insert_Discretized)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_Insert_StockInsertPointCloud)->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace
