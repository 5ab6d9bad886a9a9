// TUM RGB-D layout: rgb.txt, depth.txt, optional groundtruth.txt (camera-to-world,
// "t tx ty tz qx qy qz qw"), optional odometry.txt (the robot's odometry camera poses in its own
// world frame, the same format: chassis odometry and arm encoders through the robot model; a
// tracker takes its motion between frames as the prior), optional detections_2d.txt ("t x_min y_min width height score
// [label]"), optional masks/<t>.png (16-bit instance ids), intrinsics from camera.yaml next to
// the data or a preset (tum1 | tum2 | tum3 | kinect). Every malformed line is reported with
// file and line; missing images skip their frame with a warning and are counted.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "opo/core/camera.h"
#include "opo/core/status.h"
#include "opo/perception/rgbd.h"

namespace opo {

struct TumOptions {
  double max_time_difference_s = 0.02;  // colour <-> depth <-> pose association
  std::optional<PinholeCamera> intrinsics;  // overrides camera.yaml / preset
  std::optional<double> depth_scale;        // units per metre (default 5000)
  std::string preset;                       // used when there is no camera.yaml
};

struct TumFrameRef {
  double timestamp_s = 0.0;
  std::string rgb_path, depth_path, mask_path;  // absolute; mask empty when none
  std::optional<Eigen::Isometry3d> T_world_camera;
  std::optional<Eigen::Isometry3d> odometry_T_world_camera;  // odometry.txt
  std::vector<Detection2d> detections;
};

struct TumDataset {
  std::string root;
  PinholeCamera intrinsics;
  double depth_scale = 5000.0;
  std::vector<TumFrameRef> frames;
  int skipped_frames = 0;            // missing images or no depth within tolerance
  std::vector<std::string> warnings;
  bool has_groundtruth = false;
  bool has_odometry = false;    // odometry.txt present
  bool has_detections = false;  // detections_2d.txt present
  // masks/labels.txt: the class label of each instance id (index = id; empty: unnamed).
  std::vector<std::string> instance_labels;
};

// Intrinsics presets: tum1, tum2, tum3 (the benchmark's three Kinects), kinect (the nominal
// 525 / 319.5), icl_nuim (ICL-NUIM's renderer), 7scenes (7-Scenes and 3DMatch's Kinect).
Result<PinholeCamera> tum_preset(const std::string& name);

// Recording folder layouts: TUM (rgb.txt), ICL-NUIM's TUM-compatible release (associations.txt,
// *.gt.freiburg; intrinsics icl_nuim, depth 5000 per metre), 7-Scenes / 3DMatch
// (frame-NNNNNN.{color,depth}.png and .pose.txt; intrinsics 7scenes or camera-intrinsics.txt,
// depth in mm). Every layout is read into a TumDataset.
enum class RecordingLayout { kTum, kIclNuim, kSevenScenes };
Result<RecordingLayout> detect_layout(const std::string& dir);
// The folder in its layout (detect_layout); --intrinsics and --depth-scale (options) override
// a layout's preset.
Result<TumDataset> open_dataset(const std::string& dir, const TumOptions& options = TumOptions());
Result<TumDataset> open_tum_dataset(const std::string& dir, const TumOptions& options = TumOptions());
// Loads images (JPEG or PNG colour, 16-bit PNG depth); a corrupt or wrongly sized image is an error.
Result<RgbdFrame> load_tum_frame(const TumDataset& dataset, std::size_t index);

// Writes frames in the same layout (rgb/, depth/, masks/, the index files, camera.yaml,
// groundtruth.txt when poses are present, odometry.txt when odometry is given). Each file is written atomically.
// Trajectory text in the TUM format ("t tx ty tz qx qy qz qw" per line, '#' header lines), as
// evo_ape/evo_rpe read it.
std::string format_tum_trajectory(const std::vector<double>& timestamps_s,
                                  const std::vector<Eigen::Isometry3d>& poses, const std::string& header);

// Incremental writer of the same layout as write_tum_dataset: frames are written as they come
// (each file atomically); the index files and camera.yaml at finish().
class TumWriter {
 public:
  TumWriter(std::string dir, const PinholeCamera& intrinsics, double depth_scale = 5000.0);
  Status add(const RgbdFrame& frame, const std::optional<Eigen::Isometry3d>& odometry_T_world_camera = std::nullopt);
  Status finish();
  std::size_t frames() const { return count_; }

 private:
  std::string dir_;
  PinholeCamera K_;
  double scale_;
  std::string rgb_txt_, depth_txt_, gt_txt_, odom_txt_;
  bool any_pose_ = false, any_odometry_ = false, dirs_ready_ = false;
  std::map<int, std::string> labels_;  // instance id -> label, for masks/labels.txt
  std::size_t count_ = 0;
};

Status write_tum_dataset(const std::string& dir, const std::vector<RgbdFrame>& frames,
                         const PinholeCamera& intrinsics, double depth_scale = 5000.0);

}  // namespace opo
