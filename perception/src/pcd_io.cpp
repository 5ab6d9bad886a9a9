// PCD adapter: the only perception file with PCL I/O headers. Uses the generic PCLPointCloud2
// blob so every input field survives into the labelled output.
#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "opo/core/io.h"
#include "opo/perception/cloud.h"

namespace opo {
namespace {

int field_index(const pcl::PCLPointCloud2& blob, const std::string& name) {
  for (std::size_t i = 0; i < blob.fields.size(); ++i)
    if (blob.fields[i].name == name) return static_cast<int>(i);
  return -1;
}

Result<pcl::PCLPointCloud2> read_blob(const std::string& path) {
  if (!std::filesystem::exists(path)) return Status::not_found("cloud '" + path + "' does not exist");
  // PCL's reader is not robust to arbitrary bytes: check the header ourselves first.
  {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    bool fields = false, points = false, data = false;
    for (int k = 0; k < 40 && std::getline(in, line); ++k) {
      if (line.rfind("FIELDS ", 0) == 0) fields = true;
      if (line.rfind("WIDTH ", 0) == 0 || line.rfind("POINTS ", 0) == 0) points = true;
      if (line.rfind("DATA ", 0) == 0) {
        data = true;
        break;
      }
    }
    if (!fields || !points || !data) {
      return Status::parse_error("cloud '" + path +
                                 "' is not a readable PCD file (expected a header with FIELDS, "
                                 "WIDTH/POINTS and DATA lines)");
    }
  }
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  if (reader.read(path, blob) < 0) return Status::parse_error("cloud '" + path + "' is not a readable PCD file");
  if (blob.width * blob.height == 0 || blob.data.size() < std::size_t(blob.width) * blob.height * blob.point_step) {
    return Status::parse_error("cloud '" + path + "' is not a readable PCD file (no points or truncated data)");
  }
  for (const char* f : {"x", "y", "z"}) {
    const int k = field_index(blob, f);
    if (k < 0 || blob.fields[k].datatype != pcl::PCLPointField::FLOAT32) {
      return Status::parse_error("cloud '" + path + "': expected float fields x, y, z");
    }
  }
  return blob;
}

}  // namespace

Result<PointCloud> load_pcd(const std::string& path, std::vector<std::uint32_t>* labels) {
  auto blob = read_blob(path);
  if (!blob) return blob.status();
  const pcl::PCLPointCloud2& b = *blob;
  PointCloud c;
  c.width = static_cast<int>(b.width);
  c.height = static_cast<int>(b.height);
  const std::size_t n = static_cast<std::size_t>(b.width) * b.height;
  c.points.resize(n);
  const int fx = field_index(b, "x"), fy = field_index(b, "y"), fz = field_index(b, "z");
  int fc = field_index(b, "rgba");
  if (fc < 0) fc = field_index(b, "rgb");
  const int fl = field_index(b, "label");
  if (fc >= 0) c.rgba.resize(n);
  if (labels) labels->assign(fl >= 0 ? n : 0, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = b.data.data() + i * b.point_step;
    float x, y, z;
    std::memcpy(&x, p + b.fields[fx].offset, 4);
    std::memcpy(&y, p + b.fields[fy].offset, 4);
    std::memcpy(&z, p + b.fields[fz].offset, 4);
    c.points[i] = {x, y, z};
    if (fc >= 0) std::memcpy(&c.rgba[i], p + b.fields[fc].offset, 4);
    if (labels && fl >= 0) std::memcpy(&(*labels)[i], p + b.fields[fl].offset, 4);
  }
  return c;
}

Status write_pcd_with_labels(const std::string& input_path, const std::vector<std::uint32_t>& labels,
                             const std::string& output_path) {
  auto blob = read_blob(input_path);
  if (!blob) return blob.status();
  pcl::PCLPointCloud2 in = *blob;
  const std::size_t n = static_cast<std::size_t>(in.width) * in.height;
  if (labels.size() != n) return Status::internal("label count does not match the cloud");
  // Drop an existing label field, then append ours.
  pcl::PCLPointCloud2 lab;
  lab.width = in.width;
  lab.height = in.height;
  lab.is_dense = in.is_dense;
  pcl::PCLPointField f;
  f.name = "label";
  f.offset = 0;
  f.datatype = pcl::PCLPointField::UINT32;
  f.count = 1;
  lab.fields.push_back(f);
  lab.point_step = 4;
  lab.row_step = 4 * lab.width;
  lab.data.resize(4 * n);
  std::memcpy(lab.data.data(), labels.data(), 4 * n);
  pcl::PCLPointCloud2 base;
  const int fl = [&] {
    for (std::size_t i = 0; i < in.fields.size(); ++i)
      if (in.fields[i].name == "label") return static_cast<int>(i);
    return -1;
  }();
  if (fl >= 0) {
    // Rebuild without the old label: copy the other fields point by point.
    base.width = in.width;
    base.height = in.height;
    base.is_dense = in.is_dense;
    std::uint32_t off = 0;
    for (std::size_t i = 0; i < in.fields.size(); ++i) {
      if (static_cast<int>(i) == fl) continue;
      pcl::PCLPointField g = in.fields[i];
      g.offset = off;
      off += pcl::getFieldSize(g.datatype) * g.count;
      base.fields.push_back(g);
    }
    base.point_step = off;
    base.row_step = off * base.width;
    base.data.resize(static_cast<std::size_t>(off) * n);
    for (std::size_t p = 0; p < n; ++p) {
      for (std::size_t i = 0, k = 0; i < in.fields.size(); ++i) {
        if (static_cast<int>(i) == fl) continue;
        const auto& src = in.fields[i];
        std::memcpy(base.data.data() + p * off + base.fields[k].offset,
                    in.data.data() + p * in.point_step + src.offset,
                    pcl::getFieldSize(src.datatype) * src.count);
        ++k;
      }
    }
  } else {
    base = in;
  }
  pcl::PCLPointCloud2 out;
  if (!pcl::concatenateFields(base, lab, out)) return Status::internal("could not append the label field");
  const std::string tmp = output_path + ".tmp.pcd";
  pcl::PCDWriter writer;
  if (writer.writeBinaryCompressed(tmp, out) < 0) {
    std::filesystem::remove(tmp);
    return Status::io_error("cannot write '" + output_path + "'");
  }
  return commit_temp_file(tmp, output_path);
}

}  // namespace opo

#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

namespace opo {
namespace {
template <typename Write>
Status write_points(const std::vector<Eigen::Vector3f>& pts, const std::string& path, const char* ext, Write&& w) {
  pcl::PointCloud<pcl::PointXYZ> c;
  c.reserve(pts.size());
  for (const auto& p : pts) c.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  c.width = static_cast<std::uint32_t>(c.size());
  c.height = 1;
  const std::string tmp = path + ".tmp" + ext;
  if (w(tmp, c) < 0) {
    std::filesystem::remove(tmp);
    return Status::io_error("cannot write '" + path + "'");
  }
  return commit_temp_file(tmp, path);
}
}  // namespace

Status write_points_pcd(const std::vector<Eigen::Vector3f>& pts, const std::string& path) {
  return write_points(pts, path, ".pcd", [](const std::string& p, const pcl::PointCloud<pcl::PointXYZ>& c) {
    return pcl::PCDWriter().writeBinary(p, c);
  });
}

Status write_points_ply(const std::vector<Eigen::Vector3f>& pts, const std::string& path) {
  return write_points(pts, path, ".ply", [](const std::string& p, const pcl::PointCloud<pcl::PointXYZ>& c) {
    return pcl::PLYWriter().write(p, c, /*binary=*/true, /*use_camera=*/false);
  });
}
}  // namespace opo
