// ROS 1 bag -> TUM layout (rosbag.h).
#include "opo/datasets/rosbag.h"

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>

#include "opo/datasets/tum.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

struct Connection {
  std::string topic, type;
};

std::vector<Connection> connections(rosbag::Bag& bag) {
  std::vector<Connection> out;
  rosbag::View all(bag);
  for (const rosbag::ConnectionInfo* c : all.getConnections())
    if (std::none_of(out.begin(), out.end(), [&](const Connection& k) { return k.topic == c->topic; }))
      out.push_back({c->topic, c->datatype});
  return out;
}

std::string topic_list(const std::vector<Connection>& cs) {
  std::string s;
  for (const auto& c : cs) s += (s.empty() ? "" : ", ") + c.topic + " (" + c.type + ")";
  return s.empty() ? "none" : s;
}

Status check_topic(const std::string& bag_path, const std::vector<Connection>& cs, const std::string& topic,
                   const std::string& type, const std::string& what) {
  for (const auto& c : cs)
    if (c.topic == topic) {
      if (c.type != type)
        return Status::invalid_argument("bag '" + bag_path + "': " + what + " topic " + topic + " holds " + c.type +
                                        ", expected " + type);
      return Status::ok();
    }
  return Status::invalid_argument("bag '" + bag_path + "': no " + what + " topic " + topic + "; its topics: " + topic_list(cs));
}

std::string parent(const std::string& topic) {
  const auto k = topic.rfind('/');
  return k == std::string::npos ? std::string() : topic.substr(0, k);
}

Result<DepthImage> to_depth(const sensor_msgs::Image& m, const std::string& where) {
  DepthImage d;
  d.width = static_cast<int>(m.width);
  d.height = static_cast<int>(m.height);
  const std::size_t n = static_cast<std::size_t>(m.width) * m.height;
  const std::size_t px = m.encoding == "16UC1" ? 2 : m.encoding == "32FC1" ? 4 : 0;
  if (px == 0) return Status::parse_error(where + ": depth encoding '" + m.encoding + "', expected 16UC1 (mm) or 32FC1 (m)");
  if (m.step < m.width * px || m.data.size() < static_cast<std::size_t>(m.step) * m.height)
    return Status::parse_error(where + ": image data shorter than its size");
  if (m.is_bigendian) return Status::parse_error(where + ": big-endian depth is not supported");
  d.depth_m.resize(n);
  for (std::uint32_t v = 0; v < m.height; ++v)
    for (std::uint32_t u = 0; u < m.width; ++u) {
      const std::uint8_t* p = &m.data[static_cast<std::size_t>(v) * m.step + u * px];
      float z = 0.0f;
      if (px == 2) {
        std::uint16_t mm;
        std::memcpy(&mm, p, 2);
        z = mm * 1e-3f;
      } else {
        std::memcpy(&z, p, 4);
        if (!std::isfinite(z) || z < 0) z = 0.0f;
      }
      d.depth_m[static_cast<std::size_t>(v) * m.width + u] = z;
    }
  return d;
}

Result<ColorImage> to_color(const sensor_msgs::Image& m, const std::string& where) {
  ColorImage c;
  c.width = static_cast<int>(m.width);
  c.height = static_cast<int>(m.height);
  int px = 0, r = 0, g = 1, b = 2;
  if (m.encoding == "rgb8") px = 3;
  else if (m.encoding == "bgr8") px = 3, r = 2, b = 0;
  else if (m.encoding == "rgba8") px = 4;
  else if (m.encoding == "bgra8") px = 4, r = 2, b = 0;
  else if (m.encoding == "mono8") px = 1, r = g = b = 0;
  else return Status::parse_error(where + ": colour encoding '" + m.encoding + "', expected rgb8, bgr8, rgba8, bgra8 or mono8");
  if (m.step < m.width * px || m.data.size() < static_cast<std::size_t>(m.step) * m.height)
    return Status::parse_error(where + ": image data shorter than its size");
  c.rgb.resize(3 * static_cast<std::size_t>(m.width) * m.height);
  for (std::uint32_t v = 0; v < m.height; ++v)
    for (std::uint32_t u = 0; u < m.width; ++u) {
      const std::uint8_t* p = &m.data[static_cast<std::size_t>(v) * m.step + u * px];
      std::uint8_t* o = &c.rgb[3 * (static_cast<std::size_t>(v) * m.width + u)];
      o[0] = p[r];
      o[1] = p[g];
      o[2] = p[b];
    }
  return c;
}

}  // namespace

Result<std::vector<std::string>> bag_topics(const std::string& bag_path) {
  try {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
    std::vector<std::string> out;
    for (const auto& c : connections(bag)) out.push_back(c.topic + " " + c.type);
    return out;
  } catch (const std::exception& e) {
    return Status::parse_error("bag '" + bag_path + "': " + e.what());
  }
}

Result<BagSummary> bag_to_tum(const std::string& bag_path, const std::string& out_dir, const BagOptions& o) {
  std::error_code ec;
  const auto bytes = fs::file_size(bag_path, ec);
  if (ec) return Status::not_found("bag '" + bag_path + "': " + ec.message());
  if (static_cast<double>(bytes) > o.max_bag_bytes)
    return Status::invalid_argument("bag '" + bag_path + "': " + std::to_string(bytes) + " bytes, over the limit of " +
                                    std::to_string(static_cast<long long>(o.max_bag_bytes)));
  try {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
    const std::vector<Connection> cs = connections(bag);
    BagSummary sum;
    sum.depth_topic = o.depth_topic;
    sum.color_topic = o.color_topic;
    sum.camera_info_topic = o.camera_info_topic;
    for (const auto& c : cs) {
      if (c.type != "sensor_msgs/Image") continue;
      const bool depth = c.topic.find("depth") != std::string::npos;
      if (depth && sum.depth_topic.empty() && c.topic != sum.color_topic) sum.depth_topic = c.topic;
      if (!depth && sum.color_topic.empty() && c.topic != sum.depth_topic) sum.color_topic = c.topic;
    }
    if (sum.depth_topic.empty())
      return Status::invalid_argument("bag '" + bag_path + "': no depth image topic (an Image topic named *depth*); give --depth-topic; its topics: " + topic_list(cs));
    if (sum.color_topic.empty())
      return Status::invalid_argument("bag '" + bag_path + "': no colour image topic; give --color-topic; its topics: " + topic_list(cs));
    if (Status s = check_topic(bag_path, cs, sum.depth_topic, "sensor_msgs/Image", "depth"); !s) return s;
    if (Status s = check_topic(bag_path, cs, sum.color_topic, "sensor_msgs/Image", "colour"); !s) return s;
    if (sum.camera_info_topic.empty() && !o.intrinsics) {
      for (const auto& c : cs)
        if (c.type == "sensor_msgs/CameraInfo" && parent(c.topic) == parent(sum.color_topic)) sum.camera_info_topic = c.topic;
      for (const auto& c : cs)
        if (sum.camera_info_topic.empty() && c.type == "sensor_msgs/CameraInfo") sum.camera_info_topic = c.topic;
      if (sum.camera_info_topic.empty())
        return Status::invalid_argument("bag '" + bag_path + "': no CameraInfo topic; give --camera-info-topic or --intrinsics");
    }
    PinholeCamera K;
    if (o.intrinsics) {
      K = *o.intrinsics;
    } else {
      if (Status s = check_topic(bag_path, cs, sum.camera_info_topic, "sensor_msgs/CameraInfo", "camera info"); !s) return s;
      rosbag::View info(bag, rosbag::TopicQuery(sum.camera_info_topic));
      bool found = false;
      for (const rosbag::MessageInstance& m : info) {
        auto ci = m.instantiate<sensor_msgs::CameraInfo>();
        if (!ci) continue;
        K = PinholeCamera{ci->K[0], ci->K[4], ci->K[2], ci->K[5], static_cast<int>(ci->width), static_cast<int>(ci->height)};
        found = true;
        break;
      }
      if (!found) return Status::parse_error("bag '" + bag_path + "': topic " + sum.camera_info_topic + " has no message");
      if (Status s = K.validate(); !s)
        return Status::parse_error("bag '" + bag_path + "': " + sum.camera_info_topic + ": " + s.message());
    }
    // Pass 1: the header stamps, to pair each depth image with the nearest colour image.
    std::vector<double> depth_t, color_t;
    rosbag::View stamps(bag, rosbag::TopicQuery(std::vector<std::string>{sum.depth_topic, sum.color_topic}));
    for (const rosbag::MessageInstance& m : stamps) {
      auto im = m.instantiate<sensor_msgs::Image>();
      if (!im) continue;
      (m.getTopic() == sum.depth_topic ? depth_t : color_t).push_back(im->header.stamp.toSec());
    }
    sum.depth_messages = static_cast<int>(depth_t.size());
    sum.color_messages = static_cast<int>(color_t.size());
    std::vector<double> sorted_color = color_t;
    std::sort(sorted_color.begin(), sorted_color.end());
    std::map<double, double> pair_of;  // depth stamp -> colour stamp
    std::map<double, int> color_uses;
    for (double t : depth_t) {
      auto it = std::lower_bound(sorted_color.begin(), sorted_color.end(), t);
      double best = NAN;
      if (it != sorted_color.end()) best = *it;
      if (it != sorted_color.begin() && (std::isnan(best) || t - *(it - 1) < best - t)) best = *(it - 1);
      if (std::isnan(best) || std::abs(best - t) > o.max_time_difference_s) {
        ++sum.unpaired_depth;
        continue;
      }
      pair_of[t] = best;
      ++color_uses[best];
    }
    if (pair_of.empty())
      return Status::parse_error("bag '" + bag_path + "': none of the " + std::to_string(depth_t.size()) + " depth images on " +
                                 sum.depth_topic + " has a colour image on " + sum.color_topic + " within " +
                                 std::to_string(o.max_time_difference_s) + " s");
    if (static_cast<int>(pair_of.size()) > o.max_frames)
      return Status::invalid_argument("bag '" + bag_path + "': " + std::to_string(pair_of.size()) +
                                      " frames, over the limit of " + std::to_string(o.max_frames));
    // Pass 2: write each pair once both images have been read.
    TumWriter w(out_dir, K, 5000.0);
    std::map<double, ColorImage> colors;
    std::map<double, DepthImage> pending;
    auto flush = [&]() -> Status {
      for (auto it = pending.begin(); it != pending.end();) {
        const double tc = pair_of[it->first];
        auto c = colors.find(tc);
        if (c == colors.end()) {
          ++it;
          continue;
        }
        RgbdFrame f;
        f.timestamp_s = it->first;
        f.depth = std::move(it->second);
        f.color = c->second;
        if (f.color.width != f.depth.width || f.color.height != f.depth.height)
          return Status::parse_error("bag '" + bag_path + "': colour " + std::to_string(f.color.width) + "x" +
                                     std::to_string(f.color.height) + " and depth " + std::to_string(f.depth.width) + "x" +
                                     std::to_string(f.depth.height) + " differ in size");
        if (Status s = w.add(f); !s) return s;
        ++sum.frames;
        if (--color_uses[tc] == 0) colors.erase(c);
        it = pending.erase(it);
      }
      return Status::ok();
    };
    for (const rosbag::MessageInstance& m : stamps) {
      auto im = m.instantiate<sensor_msgs::Image>();
      if (!im) continue;
      const double t = im->header.stamp.toSec();
      const std::string where = "bag '" + bag_path + "': " + m.getTopic() + " at t = " + std::to_string(t);
      if (m.getTopic() == sum.depth_topic) {
        if (!pair_of.count(t)) continue;
        auto d = to_depth(*im, where);
        if (!d) return d.status();
        pending[t] = std::move(*d);
      } else {
        if (!color_uses.count(t) || colors.count(t)) continue;
        auto c = to_color(*im, where);
        if (!c) return c.status();
        colors[t] = std::move(*c);
      }
      if (Status s = flush(); !s) return s;
    }
    if (Status s = w.finish(); !s) return s;
    return sum;
  } catch (const std::exception& e) {
    return Status::parse_error("bag '" + bag_path + "': " + e.what());
  }
}

}  // namespace opo
