// On the real 640x480 cabinet frames at 5 cm: the whole mapping step, opo's discretized OctoMap
// insertion alone, and the reference cost of stock octomap insertPointCloud (no discretization)
// on the raw cloud of the same frames, in the same run; and the object box's yaw from the
// cabinet's fused SDF, from its faces' normals against the smallest-footprint search.
// Run: taskset -c 0 build/bin/bench_mapping
#include <benchmark/benchmark.h>

#include <octomap/OcTree.h>

#include <cmath>
#include <cstdlib>
#include <limits>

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

// The simulator's case: long rays. A camera 1.2 m above the floor of an empty 12 x 10 x 2.5 m
// room (the living room's), looking 20 degrees down, turning in place in 24 steps (the
// look-around); every 4th pixel, rays truncated at 5 m, as `opo sim` inserts its frames.
struct RoomFrames {
  std::vector<opo::PointCloud> clouds;
  std::vector<Eigen::Isometry3d> poses;
};

const RoomFrames& room_frames() {
  static const RoomFrames f = [] {
    RoomFrames out;
    const double fx = 525, fy = 525, cx = 319.5, cy = 239.5;
    const Eigen::Vector3d lo(-6, -5, 0), hi(6, 5, 2.5), c(0.7, -0.4, 1.2);
    for (int k = 0; k < 24; ++k) {
      const double yaw = 2 * M_PI * k / 24, pitch = 20.0 * M_PI / 180;
      Eigen::Matrix3d R;
      R.col(2) = Eigen::Vector3d(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), -std::sin(pitch));
      R.col(0) = R.col(2).cross(Eigen::Vector3d::UnitZ()).normalized();
      R.col(1) = R.col(2).cross(R.col(0));
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = R;
      T.translation() = c;
      opo::PointCloud cloud;
      cloud.width = 640;
      cloud.height = 480;
      for (int v = 0; v < 480; ++v)
        for (int u = 0; u < 640; ++u) {
          const Eigen::Vector3d ray_c((u - cx) / fx, (v - cy) / fy, 1.0);
          const Eigen::Vector3d d = R * ray_c;
          double t = 1e9;  // nearest wall, floor or ceiling along the ray
          for (int a = 0; a < 3; ++a) {
            if (d[a] > 1e-9) t = std::min(t, (hi[a] - c[a]) / d[a]);
            if (d[a] < -1e-9) t = std::min(t, (lo[a] - c[a]) / d[a]);
          }
          const double z = t;  // ray_c has z = 1: t is the depth
          cloud.points.push_back(z <= 8.0 ? Eigen::Vector3f((ray_c * z).cast<float>())
                                          : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
        }
      out.clouds.push_back(std::move(cloud));
      out.poses.push_back(T);
    }
    return out;
  }();
  return f;
}

opo::OccupancyMapConfig room_config() {
  opo::OccupancyMapConfig cfg;
  cfg.pixel_stride = 4;
  cfg.max_range_m = 5.0;
  return cfg;
}

// opo's insertion (bit sets over the scan's key box).
void BM_InsertRoom5m_Opo(benchmark::State& state) {
  const RoomFrames& f = room_frames();
  auto map = std::make_unique<opo::OccupancyMap>(room_config());
  std::size_t k = 0;
  for (auto _ : state) {
    map->insert(f.clouds[k % f.clouds.size()], f.poses[k % f.clouds.size()]);
    if (++k % f.clouds.size() == 0) {
      state.PauseTiming();
      map = std::make_unique<opo::OccupancyMap>(room_config());
      state.ResumeTiming();
    }
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

// The reference: stock insertPointCloud with the same arguments (discretized, lazy), the same
// points, so the same tree (test OccupancyMap.FastInsertionEqualsStockOctoMap).
void BM_InsertRoom5m_StockDiscretized(benchmark::State& state) {
  const RoomFrames& f = room_frames();
  const opo::OccupancyMapConfig cfg = room_config();
  std::vector<octomap::Pointcloud> pcs(f.clouds.size());
  for (std::size_t i = 0; i < f.clouds.size(); ++i) {
    const Eigen::Matrix3f R = f.poses[i].linear().cast<float>();
    const Eigen::Vector3f t = f.poses[i].translation().cast<float>();
    const auto& cl = f.clouds[i];
    for (std::size_t j = 0; j < cl.size(); ++j) {
      if (((j % cl.width) % cfg.pixel_stride) || ((j / cl.width) % cfg.pixel_stride) || !cl.points[j].allFinite()) continue;
      const Eigen::Vector3f w = R * cl.points[j] + t;
      pcs[i].push_back(w.x(), w.y(), w.z());
    }
  }
  auto tree = std::make_unique<octomap::OcTree>(cfg.resolution_m);
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ % pcs.size();
    const Eigen::Vector3d o = f.poses[i].translation();
    tree->insertPointCloud(pcs[i], octomap::point3d(o.x(), o.y(), o.z()), cfg.max_range_m, true, true);
    if (k % pcs.size() == 0) {
      state.PauseTiming();
      tree = std::make_unique<octomap::OcTree>(cfg.resolution_m);
      state.ResumeTiming();
    }
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_InsertRoom5m_Opo)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_InsertRoom5m_StockDiscretized)->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace
