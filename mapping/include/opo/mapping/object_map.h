// Object map: per-frame object clusters associated over time into map objects with a fused,
// voxelised cloud, a gravity-aligned box and an ellipsoid; objects closer than a gap form
// clusters for planning (paper §7.1, VP-SOM assumption).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <utility>
#include <unordered_map>
#include <vector>

#include "opo/core/box.h"
#include "opo/core/camera.h"
#include "opo/core/config.h"
#include "opo/perception/rgbd.h"
#include "opo/mapping/object_sdf.h"
#include "opo/perception/segmentation.h"

namespace opo {

// Segmentation of the half-resolution detection crops: the windows and edge lengths of the
// full-resolution defaults scaled for neighbours twice as far apart.
SegmentationConfig object_crop_segmentation();

struct ObjectMapConfig {
  double voxel_m = 0.02;                // fused object clouds
  double association_distance_m = 0.6;  // centroid distance beyond the boxes' half sizes
  int min_cluster_points = 300;         // per-frame clusters smaller than this are ignored
  double min_object_height_m = 0.08;    // flatter clusters are floor / table patches, not objects
  int min_observations = 3;             // objects seen fewer times are pruned at the end
  double min_detection_score = 0.15;
  // When the dataset comes with detections, a frame without any has no objects (the detector
  // saw none) instead of falling back to geometric segmentation.
  bool detections_only = false;
  double cluster_gap_m = 0.3;           // objects closer than this form one cluster
  double box_percentile = 0.02;         // extents from the 2nd..98th percentile (outliers)
  // SDF models: the yaw of the vertical faces when this share of the horizontal normals agree
  // on it (dominant_normal_yaw), else the smallest footprint; above 1: always the footprint.
  double min_normal_support = 0.3;
  double sdf_voxel_m = 0.02;            // per-object TSDF
  double sdf_truncation_m = 0.06;
  // Smaller objects get finer voxels: longest horizontal extent / sdf_voxels_across, between
  // sdf_min_voxel_m and sdf_voxel_m (the truncation scaled alike); 0: always sdf_voxel_m.
  double sdf_voxels_across = 30.0;
  double sdf_min_voxel_m = 0.02;
  // The depth's axial noise sigma = sdf_depth_noise_per_m * z^2 (Kinect v1, Khoshelham and
  // Elberink 2012: 1.4e-3): the SDF fuses measurements by their inverse variance
  // (ObjectSdf::integrate); 0 weighs them all the same.
  double sdf_depth_noise_per_m = 1.4e-3;
  double sdf_margin_m = 0.4;            // grid = first box inflated by this much
  int min_surface_points = 200;         // below: fit to the fused points instead of the SDF
  // Detection crops are segmented at half resolution (every other pixel and row): 4x fewer
  // pixels; the mask is expanded back to full resolution for the SDF.
  int crop_pixel_stride = 2;
  SegmentationConfig segmentation = object_crop_segmentation();
  Status validate() const;
};
void read_config(const yaml::Reader& r, ObjectMapConfig* c);
void write_config(ConfigWriter& w, const ObjectMapConfig& c);

struct MapObject {
  int id = 0;
  std::string label;
  GravityBox box;
  Ellipsoid ellipsoid;
  int n_observations = 0;
  std::vector<Eigen::Vector3f> points;  // voxelised fused cloud (world) of complete views
  std::vector<float> point_hits;        // per voxel of points: how many frames put a point in it
  std::vector<Eigen::Vector3f> partial_points;  // from truncated views: the box until a complete view
  std::vector<float> partial_hits;
  std::vector<Eigen::Vector3d> extent_history;  // box extent after each observation
  std::shared_ptr<ObjectSdf> sdf;               // truncated SDF fused from masked depth
  bool fitted_from_sdf = false;
  // The SDF fit's yaw came from the vertical faces' normals (else the smallest footprint), and
  // the share of the horizontal normals that agreed on it.
  bool yaw_from_faces = false;
  double face_support = 0.0;
};

// One object seen in one frame: its points (world) and its pixels (organised frame indices).
struct FrameObject {
  std::vector<Eigen::Vector3f> points_world;
  std::vector<int> pixels;
  std::string label;
  bool truncated = false;  // cut by the image border: a sighting, not modelled from
};

struct ObjectCluster {
  int id = 0;
  std::vector<int> object_ids;
  GravityBox box;
  Ellipsoid ellipsoid;
};

// Gravity-aligned box of points: yaw minimising the footprint area (1 degree search), extents
// from robust percentiles. With weights (one per point), the percentiles are of the weight: a
// fused cloud's voxels weighted by the frames that saw them trim stray voxels seen once.
GravityBox fit_gravity_box(const std::vector<Eigen::Vector3f>& points, double percentile = 0.02,
                           const std::vector<float>* weights = nullptr);

// The same box at a given yaw (no search): extents from the percentiles along that yaw's axes.
GravityBox fit_gravity_box_at_yaw(const std::vector<Eigen::Vector3f>& points, double yaw_rad, double percentile = 0.02,
                                  const std::vector<float>* weights = nullptr);

// The value below which a fraction q of the total weight lies (the smallest value whose
// cumulative weight reaches q * total); values and weights are reordered. Expected O(n).
double weighted_percentile(std::vector<std::pair<double, float>>* values, double q);

// Adds one frame's points to a voxelised cloud: a voxel new to the cloud keeps its first point,
// and every voxel the frame touches gains one hit, whatever the number of its points.
void add_frame_to_voxels(std::vector<Eigen::Vector3f>* points, std::vector<float>* hits,
                         const std::vector<Eigen::Vector3f>& frame_points, double voxel_m);
// Merges another voxelised cloud into one: hits of shared voxels add up.
void merge_voxels(std::vector<Eigen::Vector3f>* points, std::vector<float>* hits,
                  const std::vector<Eigen::Vector3f>& other_points, const std::vector<float>& other_hits,
                  double voxel_m);

// Object clusters of one frame in the world frame: inside each 2-D detection when given
// (largest segment after support-plane removal), else every geometric segment.
std::vector<FrameObject> extract_frame_objects(const RgbdFrame& frame, const PinholeCamera& camera,
                                               const Eigen::Isometry3d& T_world_camera,
                                               const ObjectMapConfig& config);

class ObjectMap {
 public:
  explicit ObjectMap(ObjectMapConfig config = ObjectMapConfig()) : config_(std::move(config)) {}
  // Associates one frame object with a map object (or starts a new one), adds its points and
  // fuses its masked depth into the object's SDF when the frame is given.
  void integrate(const FrameObject& object, const RgbdFrame* frame = nullptr,
                 const PinholeCamera* camera = nullptr, const Eigen::Isometry3d* T_world_camera = nullptr);
  // Prunes objects seen too rarely and refits every box; call once at the end.
  void finalize();
  const std::vector<MapObject>& objects() const { return objects_; }
  // Clusters of the objects seen at least min_observations times (all objects by default).
  std::vector<ObjectCluster> clusters(int min_observations = 0) const;

 private:
  void refit(MapObject* o) const;
  // Merges same-label objects whose boxes overlap (an object split by early partial views);
  // the object seen more often absorbs the other's points and its SDF grows over both.
  void merge_overlapping();
  ObjectMapConfig config_;
  std::vector<MapObject> objects_;
  int next_id_ = 0;
  // Per object id: voxel key -> index into its points / partial_points, kept between frames so
  // a frame's merge does not rebuild it.
  std::unordered_map<int, std::unordered_map<long long, std::size_t>> complete_index_, partial_index_;
};

}  // namespace opo
