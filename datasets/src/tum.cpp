#include "opo/datasets/tum.h"

#include <Eigen/SVD>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "opo/core/geometry.h"
#include "opo/core/io.h"
#include "opo/core/log.h"
#include "opo/core/stderr_capture.h"
#include "opo/core/yaml.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

struct Row {
  int line;
  std::vector<std::string> cols;
};

// Non-comment, non-empty rows with their 1-based line numbers.
Result<std::vector<Row>> read_rows(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::not_found("'" + path + "' does not exist or cannot be read");
  std::vector<Row> rows;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    Row r{n, {}};
    std::string tok;
    while (ls >> tok) r.cols.push_back(tok);
    rows.push_back(std::move(r));
  }
  return rows;
}

Status line_error(const std::string& file, int line, const std::string& what) {
  return Status::parse_error(file + ":" + std::to_string(line) + ": " + what);
}

bool to_double(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(*v);
}

struct Stamped {
  double t;
  std::string value;
  int line;
};

// "t filename" index with strictly increasing timestamps.
Result<std::vector<Stamped>> read_index(const std::string& path) {
  auto rows = read_rows(path);
  if (!rows) return rows.status();
  std::vector<Stamped> out;
  for (const Row& r : *rows) {
    if (r.cols.size() != 2) {
      return line_error(path, r.line, "expected 2 columns (timestamp filename), got " + std::to_string(r.cols.size()));
    }
    double t;
    if (!to_double(r.cols[0], &t)) return line_error(path, r.line, "timestamp '" + r.cols[0] + "' is not a number");
    if (!out.empty() && !(t > out.back().t)) {
      return line_error(path, r.line, "timestamp " + r.cols[0] + " is not after the previous one (line " +
                                          std::to_string(out.back().line) + ")");
    }
    out.push_back({t, r.cols[1], r.line});
  }
  return out;
}

template <typename T>
const T* nearest(const std::vector<T>& v, double t, double tol) {
  auto it = std::lower_bound(v.begin(), v.end(), t, [](const T& a, double x) { return a.t < x; });
  const T* best = nullptr;
  double bd = tol;
  for (auto c : {it, it == v.begin() ? it : it - 1}) {
    if (c == v.end()) continue;
    const double d = std::abs(c->t - t);
    if (d <= bd) {
      bd = d;
      best = &*c;
    }
  }
  return best;
}

struct StampedPose {
  double t;
  Eigen::Isometry3d T;
};
struct StampedDetections {
  double t;
  std::vector<Detection2d> d;
};

// A TUM trajectory file (groundtruth.txt, odometry.txt); none when the file does not exist.
Result<std::vector<StampedPose>> read_poses(const std::string& path) {
  std::vector<StampedPose> poses;
  if (!fs::exists(path)) return poses;
  auto rows = read_rows(path);
  if (!rows) return rows.status();
  for (const Row& r : *rows) {
    if (r.cols.size() != 8) {
      return line_error(path, r.line, "expected 8 columns (t tx ty tz qx qy qz qw), got " + std::to_string(r.cols.size()));
    }
    double v[8];
    for (int k = 0; k < 8; ++k)
      if (!to_double(r.cols[k], &v[k])) return line_error(path, r.line, "column " + std::to_string(k + 1) + " '" + r.cols[k] + "' is not a number");
    auto q = quaternion_from_xyzw(v[4], v[5], v[6], v[7]);
    if (!q) return line_error(path, r.line, q.status().message());
    if (!poses.empty() && !(v[0] > poses.back().t)) return line_error(path, r.line, "timestamp is not after the previous one");
    poses.push_back({v[0], make_pose(Eigen::Vector3d(v[1], v[2], v[3]), *q)});
  }
  return poses;
}

}  // namespace

Result<PinholeCamera> tum_preset(const std::string& name) {
  if (name == "tum1") return PinholeCamera{517.3, 516.5, 318.6, 255.3, 640, 480};
  if (name == "tum2") return PinholeCamera{520.9, 521.0, 325.1, 249.7, 640, 480};
  if (name == "tum3") return PinholeCamera{535.4, 539.2, 320.1, 247.6, 640, 480};
  if (name == "kinect") return PinholeCamera{525.0, 525.0, 319.5, 239.5, 640, 480};
  // ICL-NUIM's renderer (its fy is -480 in its own convention; the images are upright).
  if (name == "icl_nuim") return PinholeCamera{481.2, 480.0, 319.5, 239.5, 640, 480};
  if (name == "7scenes") return PinholeCamera{585.0, 585.0, 320.0, 240.0, 640, 480};
  return Status::invalid_argument("unknown intrinsics preset '" + name + "' (tum1|tum2|tum3|kinect|icl_nuim|7scenes)");
}

namespace {

// Intrinsics and depth scale of a layout with a preset: flags, else the preset.
void apply_options(TumDataset* ds, const PinholeCamera& preset, double preset_scale, const TumOptions& opt) {
  ds->intrinsics = opt.intrinsics ? *opt.intrinsics : preset;
  ds->depth_scale = opt.depth_scale ? *opt.depth_scale : preset_scale;
}

Status finish_layout(TumDataset* ds, const std::string& dir) {
  if (Status s = ds->intrinsics.validate(); !s) return Status::invalid_argument("intrinsics: " + s.message());
  if (!(ds->depth_scale > 0)) return Status::invalid_argument("depth scale must be positive");
  for (const auto& w : ds->warnings) log::warn(w);
  if (ds->frames.empty())
    return Status::parse_error("dataset '" + dir + "' has no usable frames (" + std::to_string(ds->skipped_frames) +
                               " skipped" + (ds->warnings.empty() ? std::string() : "; the first: " + ds->warnings.front()) + ")");
  return Status::ok();
}

// ICL-NUIM's TUM-compatible release: associations.txt ("t_depth depth/N.png t_rgb rgb/N.png"),
// the ground truth in *.gt.freiburg (TUM format, timestamps the frame numbers).
Result<TumDataset> open_icl_nuim(const std::string& dir, const TumOptions& opt) {
  TumDataset ds;
  ds.root = fs::absolute(dir).string();
  apply_options(&ds, *tum_preset("icl_nuim"), 5000.0, opt);
  const std::string assoc = (fs::path(dir) / "associations.txt").string();
  auto rows = read_rows(assoc);
  if (!rows) return rows.status();
  std::vector<StampedPose> poses;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() > 12 && name.substr(name.size() - 12) == ".gt.freiburg") {
      auto p = read_poses(e.path().string());
      if (!p) return p.status();
      poses = *p;
      ds.has_groundtruth = !poses.empty();
      break;
    }
  }
  for (const Row& r : *rows) {
    double td = 0, tc = 0;
    if (r.cols.size() != 4 || !to_double(r.cols[0], &td) || !to_double(r.cols[2], &tc))
      return line_error(assoc, r.line, "expected 4 columns (t_depth depth_path t_rgb rgb_path)");
    TumFrameRef f;
    f.timestamp_s = tc;
    f.depth_path = (fs::path(ds.root) / r.cols[1]).string();
    f.rgb_path = (fs::path(ds.root) / r.cols[3]).string();
    if (!fs::exists(f.rgb_path) || !fs::exists(f.depth_path)) {
      ds.warnings.push_back("associations.txt:" + std::to_string(r.line) + ": missing image; frame skipped");
      ++ds.skipped_frames;
      continue;
    }
    if (const StampedPose* p = nearest(poses, tc, opt.max_time_difference_s)) f.T_world_camera = p->T;
    ds.frames.push_back(std::move(f));
  }
  if (Status s = finish_layout(&ds, dir); !s) return s;
  return ds;
}

// 7-Scenes and 3DMatch: frame-NNNNNN.{color,depth}.png (depth in mm) and frame-NNNNNN.pose.txt
// (4 x 4 camera-to-world), in the folder itself (one sequence); 3DMatch adds
// camera-intrinsics.txt (3 x 3) one level up or here. Frames are 1/30 s apart.
Result<TumDataset> open_seven_scenes(const std::string& dir, const TumOptions& opt) {
  TumDataset ds;
  ds.root = fs::absolute(dir).string();
  PinholeCamera K = *tum_preset("7scenes");
  for (const fs::path& intr : {fs::path(dir) / "camera-intrinsics.txt", fs::path(dir).parent_path() / "camera-intrinsics.txt"}) {
    if (!fs::exists(intr)) continue;
    auto rows = read_rows(intr.string());
    if (!rows) return rows.status();
    std::vector<double> m;
    for (const Row& r : *rows)
      for (const auto& c : r.cols) {
        double v = 0;
        if (!to_double(c, &v)) return line_error(intr.string(), r.line, "'" + c + "' is not a number");
        m.push_back(v);
      }
    if (m.size() != 9) return Status::parse_error(intr.string() + ": expected a 3 x 3 matrix, got " + std::to_string(m.size()) + " numbers");
    K.fx = m[0];
    K.fy = m[4];
    K.cx = m[2];
    K.cy = m[5];
    break;
  }
  apply_options(&ds, K, 1000.0, opt);
  std::vector<std::string> stems;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const std::string suffix = ".color.png";
    if (name.rfind("frame-", 0) == 0 && name.size() > suffix.size() && name.substr(name.size() - suffix.size()) == suffix)
      stems.push_back(name.substr(0, name.size() - suffix.size()));
  }
  std::sort(stems.begin(), stems.end());
  for (const std::string& stem : stems) {
    TumFrameRef f;
    f.timestamp_s = std::stod(stem.substr(6)) / 30.0;
    f.rgb_path = (fs::path(ds.root) / (stem + ".color.png")).string();
    f.depth_path = (fs::path(ds.root) / (stem + ".depth.png")).string();
    if (!fs::exists(f.depth_path)) {
      ds.warnings.push_back(stem + ": no depth image; frame skipped");
      ++ds.skipped_frames;
      continue;
    }
    const std::string pose = (fs::path(ds.root) / (stem + ".pose.txt")).string();
    if (fs::exists(pose)) {
      auto rows = read_rows(pose);
      if (!rows) return rows.status();
      Eigen::Matrix4d M;
      int k = 0;
      for (const Row& r : *rows)
        for (const auto& c : r.cols) {
          double v = 0;
          if (k >= 16 || !to_double(c, &v)) return line_error(pose, r.line, "expected a 4 x 4 matrix of numbers");
          M(k / 4, k % 4) = v;
          ++k;
        }
      if (k != 16) return Status::parse_error(pose + ": expected a 4 x 4 matrix, got " + std::to_string(k) + " numbers");
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
      T.linear() = svd.matrixU() * svd.matrixV().transpose();  // the nearest rotation (the files carry rounding)
      if (!(T.linear().determinant() > 0) || !M.allFinite())
        return Status::parse_error(pose + ": not a rigid transform");
      T.translation() = M.topRightCorner<3, 1>();
      f.T_world_camera = T;
      ds.has_groundtruth = true;
    }
    ds.frames.push_back(std::move(f));
  }
  if (Status s = finish_layout(&ds, dir); !s) return s;
  return ds;
}

}  // namespace

Result<RecordingLayout> detect_layout(const std::string& dir) {
  if (!fs::is_directory(dir)) return Status::not_found("dataset folder '" + dir + "' does not exist");
  if (fs::exists(fs::path(dir) / "rgb.txt")) return RecordingLayout::kTum;
  if (fs::exists(fs::path(dir) / "associations.txt")) return RecordingLayout::kIclNuim;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("frame-", 0) == 0 && name.find(".color.png") != std::string::npos) return RecordingLayout::kSevenScenes;
  }
  return RecordingLayout::kTum;  // its reader says what is missing
}

Result<TumDataset> open_dataset(const std::string& dir, const TumOptions& opt) {
  auto layout = detect_layout(dir);
  if (!layout) return layout.status();
  switch (*layout) {
    case RecordingLayout::kIclNuim: return open_icl_nuim(dir, opt);
    case RecordingLayout::kSevenScenes: return open_seven_scenes(dir, opt);
    case RecordingLayout::kTum: break;
  }
  return open_tum_dataset(dir, opt);
}

Result<TumDataset> open_tum_dataset(const std::string& dir, const TumOptions& opt) {
  if (!fs::is_directory(dir)) return Status::not_found("dataset folder '" + dir + "' does not exist");
  TumDataset ds;
  ds.root = fs::absolute(dir).string();
  // Intrinsics: flags > camera.yaml > preset.
  const std::string cam_yaml = (fs::path(dir) / "camera.yaml").string();
  if (fs::exists(cam_yaml)) {
    auto text = read_text_file(cam_yaml);
    if (!text) return text.status();
    try {
      const yaml::Reader r = yaml::Reader::parse(*text, cam_yaml);
      r.expect_map({"fx", "fy", "cx", "cy", "width", "height", "depth_scale"});
      ds.intrinsics = {r.get_double("fx"), r.get_double("fy"), r.get_double("cx"), r.get_double("cy"),
                       r.get_int("width", 640), r.get_int("height", 480)};
      ds.depth_scale = r.get_double("depth_scale", 5000.0);
    } catch (const yaml::ConfigError& e) {
      return Status::parse_error(e.what());
    }
  } else if (!opt.preset.empty()) {
    auto p = tum_preset(opt.preset);
    if (!p) return p.status();
    ds.intrinsics = *p;
  } else if (!opt.intrinsics) {
    return Status::invalid_argument("dataset '" + dir + "' has no camera.yaml: give --intrinsics or a preset");
  }
  if (opt.intrinsics) ds.intrinsics = *opt.intrinsics;
  if (opt.depth_scale) ds.depth_scale = *opt.depth_scale;
  if (Status s = ds.intrinsics.validate(); !s) return Status::invalid_argument("intrinsics: " + s.message());
  if (!(ds.depth_scale > 0)) return Status::invalid_argument("depth scale must be positive");

  auto rgb = read_index((fs::path(dir) / "rgb.txt").string());
  if (!rgb) return rgb.status();
  auto depth = read_index((fs::path(dir) / "depth.txt").string());
  if (!depth) return depth.status();
  auto poses = read_poses((fs::path(dir) / "groundtruth.txt").string());
  if (!poses) return poses.status();
  ds.has_groundtruth = !poses->empty();
  auto odometry = read_poses((fs::path(dir) / "odometry.txt").string());
  if (!odometry) return odometry.status();
  ds.has_odometry = !odometry->empty();
  std::vector<StampedDetections> dets;
  const std::string det_path = (fs::path(dir) / "detections_2d.txt").string();
  if (fs::exists(det_path)) {
    ds.has_detections = true;
    auto rows = read_rows(det_path);
    if (!rows) return rows.status();
    for (const Row& r : *rows) {
      if (r.cols.size() != 6 && r.cols.size() != 7) {
        return line_error(det_path, r.line, "expected 6 or 7 columns (t x_min y_min width height score [label]), got " + std::to_string(r.cols.size()));
      }
      double v[6];
      for (int k = 0; k < 6; ++k)
        if (!to_double(r.cols[k], &v[k])) return line_error(det_path, r.line, "column " + std::to_string(k + 1) + " '" + r.cols[k] + "' is not a number");
      if (!(v[3] > 0 && v[4] > 0)) return line_error(det_path, r.line, "box width and height must be positive");
      Detection2d d{v[1], v[2], v[3], v[4], v[5], r.cols.size() == 7 ? r.cols[6] : ""};
      if (!dets.empty() && std::abs(dets.back().t - v[0]) < 1e-9) dets.back().d.push_back(d);
      else if (!dets.empty() && v[0] < dets.back().t) return line_error(det_path, r.line, "timestamps must not decrease");
      else dets.push_back({v[0], {d}});
    }
  }
  // masks/labels.txt: "id label" per line, the class of each instance id.
  const std::string labels_path = (fs::path(dir) / "masks" / "labels.txt").string();
  if (fs::exists(labels_path)) {
    auto rows = read_rows(labels_path);
    if (!rows) return rows.status();
    for (const Row& r : *rows) {
      double id = 0;
      if (r.cols.size() != 2 || !to_double(r.cols[0], &id) || id != std::floor(id) || id < 1 || id > 65535)
        return line_error(labels_path, r.line, "expected 'id label' with an instance id from 1 to 65535");
      const std::size_t k = static_cast<std::size_t>(id);
      if (ds.instance_labels.size() <= k) ds.instance_labels.resize(k + 1);
      if (!ds.instance_labels[k].empty()) return line_error(labels_path, r.line, "instance id " + r.cols[0] + " given twice");
      ds.instance_labels[k] = r.cols[1];
    }
  }
  for (const Stamped& c : *rgb) {
    const Stamped* d = nearest(*depth, c.t, opt.max_time_difference_s);
    const std::string rgb_path = (fs::path(ds.root) / c.value).string();
    if (!d) {
      ds.warnings.push_back("rgb.txt:" + std::to_string(c.line) + ": no depth image within " +
                            format_double(opt.max_time_difference_s) + " s; frame skipped");
      ++ds.skipped_frames;
      continue;
    }
    const std::string depth_path = (fs::path(ds.root) / d->value).string();
    if (!fs::exists(rgb_path) || !fs::exists(depth_path)) {
      ds.warnings.push_back("rgb.txt:" + std::to_string(c.line) + ": missing image '" +
                            (fs::exists(rgb_path) ? depth_path : rgb_path) + "'; frame skipped");
      ++ds.skipped_frames;
      continue;
    }
    TumFrameRef f;
    f.timestamp_s = c.t;
    f.rgb_path = rgb_path;
    f.depth_path = depth_path;
    if (const StampedPose* p = nearest(*poses, c.t, opt.max_time_difference_s)) f.T_world_camera = p->T;
    if (const StampedPose* p = nearest(*odometry, c.t, opt.max_time_difference_s)) f.odometry_T_world_camera = p->T;
    if (const StampedDetections* dd = nearest(dets, c.t, opt.max_time_difference_s)) f.detections = dd->d;
    const fs::path mask = fs::path(ds.root) / "masks" / (c.value.substr(c.value.find('/') + 1));
    const fs::path mask_png = fs::path(mask).replace_extension(".png");
    if (fs::exists(mask_png)) f.mask_path = mask_png.string();
    ds.frames.push_back(std::move(f));
  }
  for (const auto& w : ds.warnings) log::warn(w);
  if (ds.frames.empty()) {
    return Status::parse_error("dataset '" + dir + "' has no usable frames (" + std::to_string(ds.skipped_frames) +
                               " skipped" + (ds.warnings.empty() ? std::string() : "; the first: " + ds.warnings.front()) +
                               ")");
  }
  return ds;
}

Result<RgbdFrame> load_tum_frame(const TumDataset& ds, std::size_t index) {
  if (index >= ds.frames.size()) throw std::out_of_range("load_tum_frame: no frame " + std::to_string(index));
  const TumFrameRef& r = ds.frames[index];
  RgbdFrame f;
  f.timestamp_s = r.timestamp_s;
  f.T_world_camera = r.T_world_camera;
  f.detections = r.detections;
  // The image libraries' complaints (libjpeg's "Corrupt JPEG data ...") go into opo's message
  // or a warning naming the file, not to stderr ahead of them.
  std::string said;
  auto read_image = [&said](const std::string& path, int flags) {
    StderrCapture chatter;
    cv::Mat m = cv::imread(path, flags);
    said = chatter.text();
    if (!m.empty() && !said.empty()) log::warn("'" + path + "': " + said);
    return m;
  };
  auto because = [&said]() { return said.empty() ? std::string() : " (" + said + ")"; };
  const cv::Mat depth = read_image(r.depth_path, cv::IMREAD_ANYDEPTH);
  if (depth.empty())
    return Status::parse_error("depth image '" + r.depth_path + "' cannot be decoded (corrupt or truncated?)" + because());
  if (depth.type() != CV_16UC1) return Status::parse_error("depth image '" + r.depth_path + "' is not 16-bit single channel");
  if (depth.cols != ds.intrinsics.width || depth.rows != ds.intrinsics.height) {
    return Status::parse_error("depth image '" + r.depth_path + "' is " + std::to_string(depth.cols) + "x" +
                               std::to_string(depth.rows) + ", expected " + std::to_string(ds.intrinsics.width) +
                               "x" + std::to_string(ds.intrinsics.height));
  }
  f.depth.width = depth.cols;
  f.depth.height = depth.rows;
  f.depth.depth_m.resize(static_cast<std::size_t>(depth.cols) * depth.rows);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u)
      f.depth.depth_m[static_cast<std::size_t>(v) * depth.cols + u] =
          static_cast<float>(depth.at<std::uint16_t>(v, u) / ds.depth_scale);
  const cv::Mat bgr = read_image(r.rgb_path, cv::IMREAD_COLOR);
  if (bgr.empty())
    return Status::parse_error("colour image '" + r.rgb_path + "' cannot be decoded (corrupt or truncated?)" + because());
  if (bgr.cols != depth.cols || bgr.rows != depth.rows) {
    return Status::parse_error("colour image '" + r.rgb_path + "' size differs from its depth image");
  }
  f.color.width = bgr.cols;
  f.color.height = bgr.rows;
  f.color.rgb.resize(3 * static_cast<std::size_t>(bgr.cols) * bgr.rows);
  for (int v = 0; v < bgr.rows; ++v)
    for (int u = 0; u < bgr.cols; ++u) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
      std::uint8_t* o = &f.color.rgb[3 * (static_cast<std::size_t>(v) * bgr.cols + u)];
      o[0] = p[2];
      o[1] = p[1];
      o[2] = p[0];
    }
  if (!r.mask_path.empty()) {
    const cv::Mat m = read_image(r.mask_path, cv::IMREAD_ANYDEPTH);
    if (m.empty() || m.type() != CV_16UC1 || m.cols != depth.cols || m.rows != depth.rows) {
      return Status::parse_error("mask '" + r.mask_path + "' is not a 16-bit image of the depth size");
    }
    f.instance_mask.assign(m.begin<std::uint16_t>(), m.end<std::uint16_t>());
    f.instance_labels = ds.instance_labels;
  }
  return f;
}

std::string format_tum_trajectory(const std::vector<double>& stamps, const std::vector<Eigen::Isometry3d>& poses,
                                  const std::string& header) {
  std::string out = "# " + header + "\n# t tx ty tz qx qy qz qw\n";
  char line[256];
  for (std::size_t i = 0; i < poses.size() && i < stamps.size(); ++i) {
    const Eigen::Quaterniond q(poses[i].linear());
    const Eigen::Vector3d p = poses[i].translation();
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n", stamps[i], p.x(), p.y(), p.z(), q.x(),
                  q.y(), q.z(), q.w());
    out += line;
  }
  return out;
}

TumWriter::TumWriter(std::string dir, const PinholeCamera& K, double depth_scale)
    : dir_(std::move(dir)), K_(K), scale_(depth_scale),
      rgb_txt_("# color images\n# timestamp filename\n"),
      depth_txt_("# depth maps, 16-bit PNG\n# timestamp filename\n"),
      gt_txt_("# ground truth camera poses, camera-to-world\n# timestamp tx ty tz qx qy qz qw\n"),
      odom_txt_("# odometry camera poses (chassis odometry and arm encoders), camera-to-world in the odometry's "
                "frame\n# timestamp tx ty tz qx qy qz qw\n") {}

Status TumWriter::add(const RgbdFrame& f, const std::optional<Eigen::Isometry3d>& odometry) {
  if (!dirs_ready_) {
    std::error_code ec;
    for (const char* sub : {"rgb", "depth", "masks"}) fs::create_directories(fs::path(dir_) / sub, ec);
    if (ec) return Status::io_error("cannot create '" + dir_ + "': " + ec.message());
    dirs_ready_ = true;
  }
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%.6f", f.timestamp_s);
  const std::string stamp = buf;
  cv::Mat d(f.depth.height, f.depth.width, CV_16UC1);
  for (int v = 0; v < d.rows; ++v)
    for (int u = 0; u < d.cols; ++u) {
      const float z = f.depth.at(u, v);
      d.at<std::uint16_t>(v, u) = std::isfinite(z) && z > 0 ? static_cast<std::uint16_t>(std::min(65535.0, std::round(z * scale_))) : 0;
    }
  std::vector<unsigned char> png;
  cv::imencode(".png", d, png);
  if (Status s = write_file_atomic((fs::path(dir_) / "depth" / (stamp + ".png")).string(), std::string(png.begin(), png.end())); !s) return s;
  depth_txt_ += stamp + " depth/" + stamp + ".png\n";
  if (!f.color.rgb.empty()) {
    cv::Mat c(f.color.height, f.color.width, CV_8UC3);
    for (int v = 0; v < c.rows; ++v)
      for (int u = 0; u < c.cols; ++u) {
        const std::uint8_t* p = &f.color.rgb[3 * (static_cast<std::size_t>(v) * c.cols + u)];
        c.at<cv::Vec3b>(v, u) = {p[2], p[1], p[0]};
      }
    cv::imencode(".png", c, png);
    if (Status s = write_file_atomic((fs::path(dir_) / "rgb" / (stamp + ".png")).string(), std::string(png.begin(), png.end())); !s) return s;
    rgb_txt_ += stamp + " rgb/" + stamp + ".png\n";
  }
  for (std::size_t id = 1; id < f.instance_labels.size(); ++id)
    if (!f.instance_labels[id].empty() && f.instance_labels[id].find_first_of(" \t\n") == std::string::npos)
      labels_.emplace(static_cast<int>(id), f.instance_labels[id]);
  if (!f.instance_mask.empty()) {
    cv::Mat m(f.depth.height, f.depth.width, CV_16UC1, const_cast<std::uint16_t*>(f.instance_mask.data()));
    cv::imencode(".png", m, png);
    if (Status s = write_file_atomic((fs::path(dir_) / "masks" / (stamp + ".png")).string(), std::string(png.begin(), png.end())); !s) return s;
  }
  auto pose_line = [&](const Eigen::Isometry3d& T) {
    const Eigen::Quaterniond q(T.linear());
    const Eigen::Vector3d t = T.translation();
    std::snprintf(buf, sizeof(buf), "%s %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n", stamp.c_str(), t.x(), t.y(), t.z(), q.x(),
                  q.y(), q.z(), q.w());
    return std::string(buf);
  };
  if (f.T_world_camera) {
    any_pose_ = true;
    gt_txt_ += pose_line(*f.T_world_camera);
  }
  if (odometry) {
    any_odometry_ = true;
    odom_txt_ += pose_line(*odometry);
  }
  ++count_;
  return Status::ok();
}

Status TumWriter::finish() {
  if (!dirs_ready_) {
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec) return Status::io_error("cannot create '" + dir_ + "': " + ec.message());
  }
  std::ostringstream cam;
  cam << "fx: " << format_double(K_.fx) << "\nfy: " << format_double(K_.fy) << "\ncx: " << format_double(K_.cx)
      << "\ncy: " << format_double(K_.cy) << "\nwidth: " << K_.width << "\nheight: " << K_.height
      << "\ndepth_scale: " << format_double(scale_) << "\n";
  if (Status s = write_file_atomic((fs::path(dir_) / "camera.yaml").string(), cam.str()); !s) return s;
  if (Status s = write_file_atomic((fs::path(dir_) / "depth.txt").string(), depth_txt_); !s) return s;
  if (Status s = write_file_atomic((fs::path(dir_) / "rgb.txt").string(), rgb_txt_); !s) return s;
  if (any_pose_) {
    if (Status s = write_file_atomic((fs::path(dir_) / "groundtruth.txt").string(), gt_txt_); !s) return s;
  }
  if (any_odometry_) {
    if (Status s = write_file_atomic((fs::path(dir_) / "odometry.txt").string(), odom_txt_); !s) return s;
  }
  if (!labels_.empty()) {
    std::string text = "# instance id, label (the class of each id of masks/<t>.png)\n";
    for (const auto& [id, label] : labels_) text += std::to_string(id) + " " + label + "\n";
    if (Status s = write_file_atomic((fs::path(dir_) / "masks" / "labels.txt").string(), text); !s) return s;
  }
  return Status::ok();
}

Status write_tum_dataset(const std::string& dir, const std::vector<RgbdFrame>& frames,
                         const PinholeCamera& K, double depth_scale) {
  TumWriter w(dir, K, depth_scale);
  for (const RgbdFrame& f : frames)
    if (Status s = w.add(f); !s) return s;
  return w.finish();
}

}  // namespace opo
