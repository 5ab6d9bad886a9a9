// PCD adapter: the only perception file with PCL I/O headers. Uses the generic PCLPointCloud2
// blob so every input field survives into the labelled output.
#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "opo/core/io.h"
#include "opo/core/stderr_capture.h"
#include "opo/perception/cloud.h"

namespace opo {
namespace {

int field_index(const pcl::PCLPointCloud2& blob, const std::string& name) {
  for (std::size_t i = 0; i < blob.fields.size(); ++i)
    if (blob.fields[i].name == name) return static_cast<int>(i);
  return -1;
}

// The largest cloud opo reads (points), and fields per point: bounds on what a header may ask
// to allocate.
constexpr std::uint64_t kMaxPcdPoints = 50'000'000;
constexpr std::size_t kMaxPcdFields = 64;

// The size an LZF stream (liblzf's format, PCL's binary_compressed) unpacks to, walked without
// unpacking it: a control byte below 32 is a run of ctrl + 1 literal bytes; above, a reference
// of (ctrl >> 5) + 2 bytes (+ a length byte when ctrl >> 5 is 7) back into what came out before,
// at an offset from ctrl's low 5 bits and the next byte. Empty for a malformed stream (a run past
// its end, a reference before the output's start) or one that unpacks to more than `cap`.
std::optional<std::uint64_t> lzf_unpacked_size(std::istream& in, std::uint64_t compressed, std::uint64_t cap) {
  std::vector<char> buf(1 << 16);
  std::size_t have = 0, at = 0;
  std::uint64_t left = compressed, out = 0;
  auto next = [&](std::uint8_t* b) {  // one byte of the stream
    if (at == have) {
      if (left == 0) return false;
      have = static_cast<std::size_t>(std::min<std::uint64_t>(left, buf.size()));
      if (!in.read(buf.data(), static_cast<std::streamsize>(have))) return false;
      left -= have;
      at = 0;
    }
    *b = static_cast<std::uint8_t>(buf[at++]);
    return true;
  };
  std::uint8_t ctrl;
  while (next(&ctrl)) {
    if (ctrl < 32) {  // at most 32 literal bytes
      std::uint8_t b;
      for (unsigned k = 0; k <= ctrl; ++k)
        if (!next(&b)) return std::nullopt;
      out += ctrl + 1u;
    } else {
      std::uint64_t len = ctrl >> 5;
      std::uint8_t b;
      if (len == 7) {
        if (!next(&b)) return std::nullopt;
        len += b;
      }
      if (!next(&b)) return std::nullopt;
      const std::uint64_t back = ((ctrl & 0x1fu) << 8) + b + 1u;
      if (back > out) return std::nullopt;
      out += len + 2;
    }
    if (out > cap) return std::nullopt;
  }
  return out;
}

// PCL's reader trusts the header (it allocates what WIDTH x HEIGHT or a compressed block's
// stated size ask for, and reads non-numbers in ASCII data as 0): the header is parsed and
// checked against the file here first, so a bad file is rejected before anything large is
// allocated, with the file and line named.
Status check_pcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::io_error("cannot open cloud '" + path + "'");
  const auto fail = [&](int line, const std::string& what) {
    return Status::parse_error("cloud '" + path + "'" + (line > 0 ? ":" + std::to_string(line) : "") +
                               " is not a readable PCD file: " + what);
  };
  auto to_count = [](const std::string& t, std::uint64_t* v) {
    if (t.empty() || t.size() > 12 || t.find_first_not_of("0123456789") != std::string::npos) return false;
    *v = std::stoull(t);
    return true;
  };
  std::vector<std::string> fields;
  std::vector<std::uint64_t> sizes, counts;
  std::vector<char> types;
  std::uint64_t width = 0, height = 0, points = 0;
  bool have_width = false, have_height = false, have_points = false;
  std::string data;
  std::string line;
  int n = 0;
  while (data.empty() && std::getline(in, line)) {
    ++n;
    if (n > 100) return fail(0, "no DATA line in the first 100 lines");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    std::vector<std::string> values;
    for (std::string v; ls >> v;) values.push_back(v);
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      fields = values;
      if (fields.empty() || fields.size() > kMaxPcdFields)
        return fail(n, "FIELDS must name 1 to " + std::to_string(kMaxPcdFields) + " fields");
    } else if (key == "SIZE" || key == "COUNT") {
      auto& dst = key == "SIZE" ? sizes : counts;
      dst.clear();
      for (const auto& v : values) {
        std::uint64_t x;
        if (!to_count(v, &x) || x == 0 || (key == "SIZE" && x != 1 && x != 2 && x != 4 && x != 8) || x > 1024)
          return fail(n, key + " value '" + v + "' is not " + (key == "SIZE" ? "1, 2, 4 or 8" : "a count from 1 to 1024"));
        dst.push_back(x);
      }
    } else if (key == "TYPE") {
      types.clear();
      for (const auto& v : values) {
        if (v != "F" && v != "U" && v != "I") return fail(n, "TYPE value '" + v + "' is not F, U or I");
        types.push_back(v[0]);
      }
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::uint64_t x;
      if (values.size() != 1 || !to_count(values[0], &x) || x > kMaxPcdPoints)
        return fail(n, key + " must be one count up to " + std::to_string(kMaxPcdPoints));
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = x;
      (key == "WIDTH" ? have_width : key == "HEIGHT" ? have_height : have_points) = true;
    } else if (key == "DATA") {
      if (values.size() != 1 || (values[0] != "ascii" && values[0] != "binary" && values[0] != "binary_compressed"))
        return fail(n, "DATA must be ascii, binary or binary_compressed");
      data = values[0];
    } else {
      return fail(n, "unknown header line '" + key + "'");
    }
  }
  if (data.empty()) return fail(0, "expected a header with FIELDS, WIDTH/POINTS and DATA lines");
  if (fields.empty()) return fail(0, "no FIELDS line");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size())
    return fail(0, std::to_string(fields.size()) + " FIELDS but " + std::to_string(sizes.size()) + " SIZE, " +
                       std::to_string(types.size()) + " TYPE and " + std::to_string(counts.size()) + " COUNT values");
  if (!have_width) width = points;
  if (!have_height) height = 1;
  if (!have_points) points = width * height;
  if (width * height != points || points == 0 || points > kMaxPcdPoints)
    return fail(0, "WIDTH x HEIGHT (" + std::to_string(width) + " x " + std::to_string(height) + ") and POINTS (" +
                       std::to_string(points) + ") disagree, or are 0 or over " + std::to_string(kMaxPcdPoints));
  std::uint64_t point_step = 0, values_per_point = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    point_step += sizes[i] * counts[i];
    values_per_point += counts[i];
  }
  const std::uint64_t data_bytes = points * point_step;
  const std::streamoff header_end = in.tellg();
  in.seekg(0, std::ios::end);
  const std::uint64_t file_bytes = static_cast<std::uint64_t>(in.tellg());
  const std::uint64_t body = file_bytes - static_cast<std::uint64_t>(header_end);
  if (data == "binary" && body < data_bytes)
    return fail(0, "the header's " + std::to_string(points) + " points of " + std::to_string(point_step) + " bytes need " +
                       std::to_string(data_bytes) + " bytes of data, the file has " + std::to_string(body));
  if (data == "binary_compressed") {
    std::uint32_t sizes_le[2] = {0, 0};
    in.seekg(header_end);
    if (body < 8 || !in.read(reinterpret_cast<char*>(sizes_le), 8)) return fail(0, "the compressed block's sizes are missing");
    if (sizes_le[0] > body - 8)
      return fail(0, "the compressed block claims " + std::to_string(sizes_le[0]) + " bytes, the file has " + std::to_string(body - 8));
    if (sizes_le[1] != data_bytes)
      return fail(0, "the compressed block unpacks to " + std::to_string(sizes_le[1]) + " bytes, the header's points need " +
                         std::to_string(data_bytes));
    // The block itself, walked before PCL allocates the unpacked size for it.
    const std::optional<std::uint64_t> unpacked = lzf_unpacked_size(in, sizes_le[0], data_bytes);
    if (!unpacked || *unpacked != data_bytes)
      return fail(0, "the compressed block's " + std::to_string(sizes_le[0]) + " bytes are not an LZF stream of the " +
                         std::to_string(data_bytes) + " bytes its sizes claim");
  }
  if (data == "ascii") {
    in.clear();
    in.seekg(header_end);
    std::uint64_t rows = 0;
    while (rows < points && std::getline(in, line)) {
      ++n;
      std::istringstream ls(line);
      std::uint64_t k = 0;
      for (std::string t; ls >> t; ++k) {
        char* end = nullptr;
        std::strtod(t.c_str(), &end);
        if (end == t.c_str() || *end != '\0') return fail(n, "'" + t + "' is not a number");
      }
      if (k == 0) continue;  // a blank line
      if (k != values_per_point)
        return fail(n, std::to_string(k) + " values where each point has " + std::to_string(values_per_point));
      ++rows;
    }
    if (rows < points) return fail(0, "the header says " + std::to_string(points) + " points, the data has " + std::to_string(rows));
  }
  return Status::ok();
}

Result<pcl::PCLPointCloud2> read_blob(const std::string& path) {
  if (!std::filesystem::exists(path)) return Status::not_found("cloud '" + path + "' does not exist");
  if (Status s = check_pcd(path); !s) return s;
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  StderrCapture chatter;  // PCL says what is wrong on stderr; it goes into the message
  const int rc = reader.read(path, blob);
  const std::string said = chatter.text();
  if (rc < 0)
    return Status::parse_error("cloud '" + path + "' is not a readable PCD file" +
                               (said.empty() ? "" : " (PCL: " + said + ")"));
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
  StderrCapture chatter;  // PCL says what went wrong on stderr; it goes into the message
  const int rc = writer.writeBinaryCompressed(tmp, out);
  const std::string said = chatter.text();
  if (rc < 0) {
    std::filesystem::remove(tmp);
    return Status::io_error("cannot write '" + output_path + "'" + (said.empty() ? "" : " (PCL: " + said + ")"));
  }
  return commit_temp_file(tmp, output_path);
}

}  // namespace opo

#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

namespace opo {
namespace {
template <typename Point, typename Write>
Status write_points(const std::vector<Eigen::Vector3f>& pts, const std::vector<std::uint32_t>* rgb, const std::string& path,
                    const char* ext, Write&& w) {
  if (rgb && rgb->size() != pts.size())
    return Status::internal("write '" + path + "': " + std::to_string(rgb->size()) + " colours for " +
                            std::to_string(pts.size()) + " points");
  pcl::PointCloud<Point> c;
  c.reserve(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Point q;
    q.x = pts[i].x();
    q.y = pts[i].y();
    q.z = pts[i].z();
    if constexpr (std::is_same_v<Point, pcl::PointXYZRGB>) {
      const std::uint32_t v = (*rgb)[i];
      q.r = (v >> 16) & 0xFF;
      q.g = (v >> 8) & 0xFF;
      q.b = v & 0xFF;
    }
    c.push_back(q);
  }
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

Status write_points_pcd(const std::vector<Eigen::Vector3f>& pts, const std::string& path, const std::vector<std::uint32_t>* rgb) {
  auto w = [](const std::string& p, const auto& c) { return pcl::PCDWriter().writeBinary(p, c); };
  return rgb ? write_points<pcl::PointXYZRGB>(pts, rgb, path, ".pcd", w) : write_points<pcl::PointXYZ>(pts, rgb, path, ".pcd", w);
}

Status write_points_ply(const std::vector<Eigen::Vector3f>& pts, const std::string& path, const std::vector<std::uint32_t>* rgb) {
  auto w = [](const std::string& p, const auto& c) { return pcl::PLYWriter().write(p, c, /*binary=*/true, /*use_camera=*/false); };
  return rgb ? write_points<pcl::PointXYZRGB>(pts, rgb, path, ".ply", w) : write_points<pcl::PointXYZ>(pts, rgb, path, ".ply", w);
}

Status write_mesh_ply(const std::vector<Eigen::Vector3f>& vertices, const std::vector<std::int32_t>& vertex_values,
                      const std::string& value_name, const std::vector<std::array<std::int32_t, 3>>& triangles,
                      const std::string& path) {
  if (vertex_values.size() != vertices.size())
    return Status::internal("write '" + path + "': " + std::to_string(vertex_values.size()) + " values for " +
                            std::to_string(vertices.size()) + " vertices");
  std::ostringstream os(std::ios::binary);
  os << "ply\nformat binary_little_endian 1.0\ncomment opo\nelement vertex " << vertices.size()
     << "\nproperty float x\nproperty float y\nproperty float z\nproperty int " << value_name << "\nelement face "
     << triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  auto put = [&](const auto& v) {  // little-endian (x86_64)
    os.write(reinterpret_cast<const char*>(&v), sizeof(v));
  };
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    put(vertices[i].x());
    put(vertices[i].y());
    put(vertices[i].z());
    put(vertex_values[i]);
  }
  for (const auto& t : triangles) {
    put(static_cast<std::uint8_t>(3));
    for (std::int32_t k : t) put(k);
  }
  return write_file_atomic(path, os.str());
}
}  // namespace opo
