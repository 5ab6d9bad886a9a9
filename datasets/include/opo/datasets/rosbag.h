// ROS 1 bags (how TUM RGB-D, among others, is distributed) as recordings: the depth and colour
// sensor_msgs/Image topics and a sensor_msgs/CameraInfo are written out in the TUM layout
// (tum.h), which every opo command then reads. rosbag stays inside rosbag.cpp.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "opo/core/camera.h"
#include "opo/core/status.h"

namespace opo {

struct BagOptions {
  // Empty: chosen from the bag. Depth: the first Image topic whose name holds "depth"; colour:
  // the first other Image topic; camera info: the CameraInfo topic next to the colour topic
  // (same namespace), else the first CameraInfo topic.
  std::string depth_topic, color_topic, camera_info_topic;
  std::optional<PinholeCamera> intrinsics;  // instead of the camera info
  double max_time_difference_s = 0.02;      // colour <-> depth association (TUM's associate.py)
  // Largest bag read, and the largest number of frames written (docs/limits.md).
  double max_bag_bytes = 64e9;
  int max_frames = 100000;
};

struct BagSummary {
  std::string depth_topic, color_topic, camera_info_topic;
  int depth_messages = 0, color_messages = 0, frames = 0;
  int unpaired_depth = 0;  // no colour image within max_time_difference_s
};

// The bag's topics and their message types ("topic type" per entry), for messages and --help.
Result<std::vector<std::string>> bag_topics(const std::string& bag_path);

// Writes the bag's frames into `out_dir` in the TUM layout (rgb/, depth/ as 16-bit PNG at 5000
// units per metre, rgb.txt, depth.txt, camera.yaml). Depth encodings 16UC1 (mm) and 32FC1 (m);
// colour rgb8, bgr8, rgba8, bgra8, mono8. Each depth image is paired with the nearest colour image
// in time (header stamps) and stamped with the depth's time. Errors name the bag, the topic and
// what was expected; a corrupt bag is a parse error.
Result<BagSummary> bag_to_tum(const std::string& bag_path, const std::string& out_dir, const BagOptions& options);

}  // namespace opo
