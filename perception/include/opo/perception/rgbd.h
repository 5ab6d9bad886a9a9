// RGB-D frames in plain buffers (no OpenCV in public headers) and depth -> organised cloud.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "opo/core/camera.h"
#include "opo/perception/cloud.h"

namespace opo {

struct DepthImage {
  int width = 0, height = 0;
  std::vector<float> depth_m;  // row-major; 0 or NaN = no measurement
  float at(int u, int v) const { return depth_m[static_cast<std::size_t>(v) * width + u]; }
};

struct ColorImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel
};

struct Detection2d {
  double x_min_px = 0, y_min_px = 0, width_px = 0, height_px = 0;
  double score = 0;
  std::string label;  // empty when the file has none
};

struct RgbdFrame {
  double timestamp_s = 0.0;
  DepthImage depth;
  ColorImage color;
  std::optional<Eigen::Isometry3d> T_world_camera;  // ground truth / given pose
  std::vector<Detection2d> detections;
  std::vector<std::uint16_t> instance_mask;          // empty, or width*height (0 = none)
  // The class label of each instance id (index = id) when the detector gives one; objects of an
  // unnamed id are labelled "instance_<id>".
  std::vector<std::string> instance_labels;
  // Instance ids whose mask is cut by the image border (a detector's truncated detections):
  // mapping counts them as sightings but does not model the object from them.
  std::vector<std::uint16_t> truncated_ids;
};

// Organised cloud in the camera frame; pixels outside [min_range, max_range] are NaN. Colour is
// copied when the frame has it.
PointCloud depth_to_cloud(const RgbdFrame& frame, const PinholeCamera& camera, double min_range_m = 0.3,
                          double max_range_m = 8.0);

}  // namespace opo
