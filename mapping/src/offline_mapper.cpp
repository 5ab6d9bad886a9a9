#include "opo/mapping/offline_mapper.h"

#include <chrono>
#include <map>
#include <sstream>

#include "opo/core/io.h"
#include "opo/core/yaml.h"

namespace opo {

Result<OfflineMappingConfig> load_mapping_config(const std::string& path) {
  auto text = read_text_file(path);
  if (!text) return Status(text.status().code(), "mapping config: " + text.status().message());
  try {
    const yaml::Reader r = yaml::Reader::parse(*text, path);
    OfflineMappingConfig c;
    if (r.node().IsNull()) return c;
    r.expect_map({"octomap", "objects", "segmentation", "tracking"});
    if (r.has("tracking")) {
      const yaml::Reader t = r.child("tracking");
      t.expect_map({"object_landmarks", "landmark_min_observations", "landmark_box_sigma_px", "landmark_window",
                    "photometric_weight", "max_range_m"});
      c.object_landmarks = t.get_bool("object_landmarks", c.object_landmarks);
      c.landmark_min_observations = t.get_int("landmark_min_observations", c.landmark_min_observations);
      c.landmarks.box_sigma_px = t.get_double("landmark_box_sigma_px", c.landmarks.box_sigma_px);
      c.landmarks.window = t.get_int("landmark_window", c.landmarks.window);
      c.tracking.photometric_weight = t.get_double("photometric_weight", c.tracking.photometric_weight);
      c.tracking.max_range_m = t.get_double("max_range_m", c.tracking.max_range_m);
      if (!(c.landmarks.box_sigma_px > 0)) t.fail("landmark_box_sigma_px must be > 0");
      if (c.landmarks.window < 1) t.fail("landmark_window must be >= 1");
      if (!(c.tracking.photometric_weight >= 0)) t.fail("photometric_weight must be >= 0");
      if (!(c.tracking.max_range_m > c.tracking.min_range_m)) t.fail("max_range_m must exceed the 0.3 m minimum range");
    }
    if (r.has("octomap")) {
      const yaml::Reader o = r.child("octomap");
      o.expect_map({"resolution_m", "max_range_m", "pixel_stride"});
      c.occupancy.resolution_m = o.get_double("resolution_m", c.occupancy.resolution_m);
      c.occupancy.max_range_m = o.get_double("max_range_m", c.occupancy.max_range_m);
      c.occupancy.pixel_stride = o.get_int("pixel_stride", c.occupancy.pixel_stride);
      if (!(c.occupancy.resolution_m >= 0.01 && c.occupancy.resolution_m <= 1.0)) o.fail("resolution_m must be in [0.01, 1]");
      if (!(c.occupancy.max_range_m > 0.1)) o.fail("max_range_m must be > 0.1");
      if (c.occupancy.pixel_stride < 1) o.fail("pixel_stride must be >= 1");
    }
    if (r.has("objects")) {
      const yaml::Reader o = r.child("objects");
      o.expect_map({"voxel_m", "association_distance_m", "min_cluster_points", "min_object_height_m",
                    "min_observations", "min_detection_score", "cluster_gap_m", "crop_pixel_stride", "sdf_voxel_m",
                    "sdf_truncation_m", "sdf_margin_m", "sdf_depth_noise_per_m", "sdf_voxels_across", "sdf_min_voxel_m",
                    "min_normal_support"});
      auto& b = c.objects;
      b.voxel_m = o.get_double("voxel_m", b.voxel_m);
      b.association_distance_m = o.get_double("association_distance_m", b.association_distance_m);
      b.min_cluster_points = o.get_int("min_cluster_points", b.min_cluster_points);
      b.min_object_height_m = o.get_double("min_object_height_m", b.min_object_height_m);
      b.min_observations = o.get_int("min_observations", b.min_observations);
      b.min_detection_score = o.get_double("min_detection_score", b.min_detection_score);
      b.cluster_gap_m = o.get_double("cluster_gap_m", b.cluster_gap_m);
      b.crop_pixel_stride = o.get_int("crop_pixel_stride", b.crop_pixel_stride);
      b.sdf_voxel_m = o.get_double("sdf_voxel_m", b.sdf_voxel_m);
      b.sdf_truncation_m = o.get_double("sdf_truncation_m", b.sdf_truncation_m);
      b.sdf_margin_m = o.get_double("sdf_margin_m", b.sdf_margin_m);
      b.sdf_depth_noise_per_m = o.get_double("sdf_depth_noise_per_m", b.sdf_depth_noise_per_m);
      b.sdf_voxels_across = o.get_double("sdf_voxels_across", b.sdf_voxels_across);
      b.sdf_min_voxel_m = o.get_double("sdf_min_voxel_m", b.sdf_min_voxel_m);
      if (!(b.sdf_voxels_across >= 0)) o.fail("sdf_voxels_across must be >= 0 (0: always sdf_voxel_m)");
      if (!(b.sdf_min_voxel_m > 0)) o.fail("sdf_min_voxel_m must be positive");
      if (!(b.sdf_depth_noise_per_m >= 0)) o.fail("sdf_depth_noise_per_m must be >= 0 (0: every measurement weighs the same)");
      b.min_normal_support = o.get_double("min_normal_support", b.min_normal_support);
      if (!(b.min_normal_support >= 0)) o.fail("min_normal_support must be >= 0 (above 1: always the smallest footprint)");
      if (!(b.voxel_m > 0 && b.sdf_voxel_m > 0 && b.sdf_truncation_m > 0)) o.fail("voxel sizes and truncation must be positive");
      if (b.crop_pixel_stride < 1) o.fail("crop_pixel_stride must be >= 1");
    }
    if (r.has("segmentation")) read_segmentation_config(r.child("segmentation"), &c.objects.segmentation);
    return c;
  } catch (const yaml::ConfigError& e) {
    return Status::parse_error(e.what());
  }
}

std::string mapping_config_to_yaml(const OfflineMappingConfig& c) {
  std::ostringstream os;
  const auto& b = c.objects;
  os << "octomap:\n  resolution_m: " << format_double(c.occupancy.resolution_m)
     << "\n  max_range_m: " << format_double(c.occupancy.max_range_m) << "\n  pixel_stride: " << c.occupancy.pixel_stride
     << "\nobjects:\n  voxel_m: " << format_double(b.voxel_m)
     << "\n  association_distance_m: " << format_double(b.association_distance_m)
     << "\n  min_cluster_points: " << b.min_cluster_points
     << "\n  min_object_height_m: " << format_double(b.min_object_height_m)
     << "\n  min_observations: " << b.min_observations
     << "\n  min_detection_score: " << format_double(b.min_detection_score)
     << "\n  cluster_gap_m: " << format_double(b.cluster_gap_m) << "\n  crop_pixel_stride: " << b.crop_pixel_stride
     << "\n  sdf_voxel_m: " << format_double(b.sdf_voxel_m) << "\n  sdf_truncation_m: " << format_double(b.sdf_truncation_m)
     << "\n  sdf_margin_m: " << format_double(b.sdf_margin_m)
     << "\n  sdf_depth_noise_per_m: " << format_double(b.sdf_depth_noise_per_m)
     << "\n  sdf_voxels_across: " << format_double(b.sdf_voxels_across)
     << "\n  sdf_min_voxel_m: " << format_double(b.sdf_min_voxel_m)
     << "\n  min_normal_support: " << format_double(b.min_normal_support)
     << "\ntracking:\n  object_landmarks: " << (c.object_landmarks ? "true" : "false")
     << "\n  landmark_min_observations: " << c.landmark_min_observations
     << "\n  landmark_box_sigma_px: " << format_double(c.landmarks.box_sigma_px)
     << "\n  landmark_window: " << c.landmarks.window
     << "\n  photometric_weight: " << format_double(c.tracking.photometric_weight)
     << "\n  max_range_m: " << format_double(c.tracking.max_range_m) << "\nsegmentation:\n"
     << segmentation_config_to_yaml(b.segmentation, "  ");
  return os.str();
}


Eigen::Isometry3d initial_tracking_pose(const TumDataset& ds) {
  for (const auto& f : ds.frames) {
    if (f.T_world_camera) return *f.T_world_camera;
    break;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // columns: camera x, y, z in the world
  return T;
}

Result<OfflineMappingResult> map_dataset(
    const TumDataset& ds, const OfflineMappingConfig& cfg, bool use_gt,
    const std::function<void(std::size_t, std::size_t, double)>& progress) {
  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  OfflineMappingResult r;
  r.occupancy = std::make_unique<OccupancyMap>(cfg.occupancy);
  ObjectMapConfig ocfg = cfg.objects;
  ocfg.detections_only = ocfg.detections_only || ds.has_detections;
  r.objects = std::make_unique<ObjectMap>(ocfg);
  r.tracked = !use_gt;
  Tracker tracker(cfg.tracking);
  LandmarkWindow window(cfg.landmarks);
  const Eigen::Isometry3d T_init = initial_tracking_pose(ds);
  const auto t0 = Clock::now();
  for (std::size_t i = 0; i < ds.frames.size(); ++i) {
    auto t = Clock::now();
    auto frame = load_tum_frame(ds, i);
    if (!frame) return Status(StatusCode::kInternal, frame.status().message());
    r.ms_load += ms_since(t);
    Eigen::Isometry3d T;
    if (use_gt) {
      if (!frame->T_world_camera) {
        ++r.frames_without_pose;
        continue;
      }
      T = *frame->T_world_camera;
    } else {
      t = Clock::now();
      TrackResult tr = tracker.track(*frame, ds.intrinsics, std::nullopt, T_init);
      r.ms_tracking += ms_since(t);
      r.tracking.push_back(tr);
      if (!tr.ok()) {
        ++r.tracking_fallbacks;
        window.reset();
        r.trajectory.push_back(tr.T_world_camera);
        r.timestamps_s.push_back(frame->timestamp_s);
        if (progress) {
          const double s = std::chrono::duration<double>(Clock::now() - t0).count();
          progress(i + 1, ds.frames.size(), (i + 1) / std::max(s, 1e-9));
        }
        continue;
      }
      T = tr.T_world_camera;
      if (cfg.object_landmarks) {
        std::map<int, Ellipsoid> good;
        for (const MapObject& o : r.objects->objects())
          if (o.n_observations >= cfg.landmark_min_observations) good[o.id] = o.ellipsoid;
        std::vector<ObservedBox> boxes;
        for (const Detection2d& d : frame->detections)
          if (d.score >= ocfg.min_detection_score)
            boxes.push_back({ImageBox{d.x_min_px, d.y_min_px, d.x_min_px + d.width_px, d.y_min_px + d.height_px}, -1});
        int used = 0;
        T = window.add_and_optimise(T, boxes, good, ds.intrinsics, &used);
        r.landmark_boxes += used;
        tracker.correct_last_pose(T);
        r.tracking.back().T_world_camera = T;
      }
      frame.value().T_world_camera = T;
    }
    t = Clock::now();
    const PointCloud cloud = depth_to_cloud(*frame, ds.intrinsics);
    r.ms_load += ms_since(t);
    t = Clock::now();
    r.occupancy->insert(cloud, T);
    r.ms_octomap += ms_since(t);
    t = Clock::now();
    for (const FrameObject& fo : extract_frame_objects(*frame, ds.intrinsics, T, ocfg)) {
      r.objects->integrate(fo, &*frame, &ds.intrinsics, &T);
    }
    r.ms_objects += ms_since(t);
    r.trajectory.push_back(T);
    r.timestamps_s.push_back(frame->timestamp_s);
    if (progress) {
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      progress(i + 1, ds.frames.size(), (i + 1) / std::max(s, 1e-9));
    }
  }
  r.objects->finalize();
  r.total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

}  // namespace opo
