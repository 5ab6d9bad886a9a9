// opo segment: geometric object segmentation of one PCD cloud.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <utility>
#include <vector>

#include "commands.h"
#include "opo/core/io.h"
#include "opo/core/log.h"
#include "opo/perception/segmentation.h"

namespace opo::apps {
namespace {

struct SegmentOptions {
  std::string cloud, out, config, png, truth_png;
};

cv::Vec3b label_color(std::uint32_t l) {
  if (l == 0) return {0, 0, 0};
  if (l == 1) return {90, 90, 90};
  const std::uint32_t h = l * 2654435761u;
  return {static_cast<uchar>(64 + (h & 0xBF)), static_cast<uchar>(64 + ((h >> 8) & 0xBF)),
          static_cast<uchar>(64 + ((h >> 16) & 0xBF))};
}

Status write_label_png(const PointCloud& c, const std::vector<std::uint32_t>& labels, const std::string& path) {
  cv::Mat img;
  if (c.organized()) {
    img.create(c.height, c.width, CV_8UC3);
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) img.at<cv::Vec3b>(v, u) = label_color(labels[static_cast<std::size_t>(v) * c.width + u]);
  } else {
    // Unorganised: project with Kinect-like intrinsics (sensor at the origin, z forward).
    img = cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
    cv::Mat depth(480, 640, CV_32F, cv::Scalar(1e9));
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3f& p = c.points[i];
      if (!p.allFinite() || p.z() <= 0.05f) continue;
      const int u = static_cast<int>(525.0f * p.x() / p.z() + 320.0f), v = static_cast<int>(525.0f * p.y() / p.z() + 240.0f);
      if (u < 0 || v < 0 || u >= 640 || v >= 480 || depth.at<float>(v, u) < p.z()) continue;
      depth.at<float>(v, u) = p.z();
      img.at<cv::Vec3b>(v, u) = label_color(labels[i]);
    }
  }
  std::vector<unsigned char> buf;
  cv::imencode(".png", img, buf);
  return write_file_atomic(path, std::string(buf.begin(), buf.end()));
}

// An output file's folder must exist and be writable (checked before any work).
Status check_output_file(const std::string& flag, const std::string& path) {
  if (path.empty()) return Status::ok();
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    return Status::invalid_argument(flag + " '" + path + "': the folder '" + dir.string() + "' does not exist");
  if (::access(dir.c_str(), W_OK) != 0)
    return Status::io_error(flag + " '" + path + "': the folder '" + dir.string() + "' is not writable");
  return Status::ok();
}

int run_segment(const SegmentOptions& o, std::ostream& out, std::ostream& err) {
  for (const auto& [flag, path] :
       {std::pair<std::string, std::string>{"--out", o.out}, {"--png", o.png}, {"--truth-png", o.truth_png}})
    if (Status s = check_output_file(flag, path); !s) return report_error(err, "segment", s);
  SegmentationConfig cfg;
  if (!o.config.empty()) {
    auto c = load_segmentation_config(o.config);
    if (!c) return report_error(err, "segment", c.status());
    cfg = *c;
  }
  std::vector<std::uint32_t> truth;
  auto cloud = load_pcd(o.cloud, &truth);
  if (!cloud) return report_error(err, "segment", cloud.status());
  if (cloud->size() > static_cast<std::size_t>(cfg.max_points))
    return report_error(err, "segment",
                        Status::invalid_argument(log::cat("cloud '", o.cloud, "' has ", cloud->size(), " points; opo segment takes at most ",
                                                          cfg.max_points, " (the segmentation config's max_points)")));
  log::info(log::cat("segmenting ", cloud->size(), " points (", cloud->width, "x", cloud->height, ")"));
  const SegmentationResult r = segment_cloud(*cloud, cfg);
  // All outputs are written to temporary files beside their destinations first and moved into
  // place only when every one was written: a failing --png leaves no label PCD behind.
  std::vector<std::pair<std::string, std::string>> staged;  // temporary, destination
  auto discard = [&]() {
    for (const auto& [tmp, dest] : staged) std::remove(tmp.c_str());
  };
  auto stage = [&](const std::string& dest, const std::function<Status(const std::string&)>& write) {
    const std::string tmp = dest + ".tmp." + std::to_string(::getpid());
    staged.emplace_back(tmp, dest);
    return write(tmp);
  };
  std::vector<std::function<Status()>> writes = {
      [&] { return stage(o.out, [&](const std::string& t) { return write_pcd_with_labels(o.cloud, r.labels, t); }); }};
  if (!o.png.empty())
    writes.push_back([&] { return stage(o.png, [&](const std::string& t) { return write_label_png(*cloud, r.labels, t); }); });
  if (!o.truth_png.empty() && !truth.empty())
    writes.push_back([&] { return stage(o.truth_png, [&](const std::string& t) { return write_label_png(*cloud, truth, t); }); });
  for (const auto& w : writes) {
    if (Status s = w(); !s) {
      discard();
      return report_error(err, "segment", s);
    }
  }
  for (const auto& [tmp, dest] : staged) {
    if (Status s = commit_temp_file(tmp, dest); !s) {
      discard();
      return report_error(err, "segment", s);
    }
  }
  out << "segments: " << r.num_segments << ", support plane: " << (r.plane_found ? "yes" : "no");
  if (!truth.empty()) out << ", mean best-match IoU vs the input's labels: " << mean_best_match_iou(truth, r.labels);
  out << "\nwrote " << o.out << "\n";
  return 0;
}

}  // namespace

Command make_segment_command() {
  auto o = std::make_shared<SegmentOptions>();
  Command c;
  c.setup = [o](CLI::App& app) {
    CLI::App* sub = app.add_subcommand(
        "segment", "Segment a PCD cloud into support plane and objects; writes the same points plus a label field "
                   "(0 invalid/unlabelled, 1 support plane, 2.. objects)");
    sub->add_option("--cloud", o->cloud, "input PCD (organised or not)")->required();
    sub->add_option("--out", o->out, "output PCD")->required();
    sub->add_option("--config", o->config, "segmentation YAML");
    sub->add_option("--png", o->png, "also write the label image (unorganised clouds are projected)");
    sub->add_option("--truth-png", o->truth_png, "also write the input's own labels as an image");
    return sub;
  };
  c.run = [o](std::ostream& out, std::ostream& err) { return run_segment(*o, out, err); };
  return c;
}

}  // namespace opo::apps
