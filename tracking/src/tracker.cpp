#include "opo/tracking/tracker.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "opo/core/geometry.h"
#include "opo/perception/normal_yaw.h"

namespace opo {

const char* track_status_name(TrackStatus s) {
  switch (s) {
    case TrackStatus::kInitialised: return "initialised";
    case TrackStatus::kTracked: return "tracked";
    case TrackStatus::kOdometryOnly: return "odometry_only";
    case TrackStatus::kFallback: return "fallback";
  }
  return "?";
}

namespace {

struct Surfel {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();
  Eigen::Vector3f n = Eigen::Vector3f::Zero();
  float w = 0.0f;
  float intensity = -1.0f;  // grey 0..1, -1 when the frames had no colour
};

// Grey image (0..1), box-blurred, with central-difference gradients: the photometric term.
struct GreyImage {
  int W = 0, H = 0;
  std::vector<float> g, gx, gy;
  bool empty() const { return g.empty(); }
  // Bilinear intensity and gradient at (u, v); false outside.
  bool sample(double u, double v, float* i, float* dx, float* dy) const {
    if (!(u >= 1 && v >= 1 && u < W - 2 && v < H - 2)) return false;
    const int x = static_cast<int>(u), y = static_cast<int>(v);
    const float a = static_cast<float>(u - x), b = static_cast<float>(v - y);
    auto bl = [&](const std::vector<float>& im) {
      const std::size_t k = static_cast<std::size_t>(y) * W + x;
      return (1 - a) * (1 - b) * im[k] + a * (1 - b) * im[k + 1] + (1 - a) * b * im[k + W] + a * b * im[k + W + 1];
    };
    *i = bl(g);
    *dx = bl(gx);
    *dy = bl(gy);
    return true;
  }
};

float grey_of(const std::uint8_t* rgb) { return (0.299f * rgb[0] + 0.587f * rgb[1] + 0.114f * rgb[2]) / 255.0f; }

GreyImage grey_image(const RgbdFrame& f, int blur) {
  GreyImage im;
  if (f.color.rgb.empty() || f.color.width != f.depth.width || f.color.height != f.depth.height) return im;
  im.W = f.color.width;
  im.H = f.color.height;
  const std::size_t n = static_cast<std::size_t>(im.W) * im.H;
  std::vector<float> raw(n), tmp(n);
  for (std::size_t i = 0; i < n; ++i)
    raw[i] = grey_of(f.color.rgb.data() + 3 * i);
  // Separable box blur of radius `blur`.
  im.g.assign(n, 0.0f);
  for (int y = 0; y < im.H; ++y)
    for (int x = 0; x < im.W; ++x) {
      float acc = 0;
      int c = 0;
      for (int d = -blur; d <= blur; ++d) {
        const int xx = x + d;
        if (xx < 0 || xx >= im.W) continue;
        acc += raw[static_cast<std::size_t>(y) * im.W + xx];
        ++c;
      }
      tmp[static_cast<std::size_t>(y) * im.W + x] = acc / c;
    }
  for (int y = 0; y < im.H; ++y)
    for (int x = 0; x < im.W; ++x) {
      float acc = 0;
      int c = 0;
      for (int d = -blur; d <= blur; ++d) {
        const int yy = y + d;
        if (yy < 0 || yy >= im.H) continue;
        acc += tmp[static_cast<std::size_t>(yy) * im.W + x];
        ++c;
      }
      im.g[static_cast<std::size_t>(y) * im.W + x] = acc / c;
    }
  im.gx.assign(n, 0.0f);
  im.gy.assign(n, 0.0f);
  for (int y = 1; y < im.H - 1; ++y)
    for (int x = 1; x < im.W - 1; ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * im.W + x;
      im.gx[k] = 0.5f * (im.g[k + 1] - im.g[k - 1]);
      im.gy[k] = 0.5f * (im.g[k + im.W] - im.g[k - im.W]);
    }
  return im;
}

struct SourcePoint {
  Eigen::Vector3f p;  // camera frame
  Eigen::Vector3f n;  // camera frame, facing the camera
  int level_mask;     // bit l: used at level l
  float intensity;    // grey 0..1, -1 without colour
};

std::uint64_t voxel_key(const Eigen::Vector3f& p, float inv_voxel) {
  const auto q = [&](float x) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x * inv_voxel)) + (1 << 20)) & 0x1FFFFF; };
  return q(p.x()) | (q(p.y()) << 21) | (q(p.z()) << 42);
}

// Points with normals from the organised depth at `stride` (normals from the neighbours `stride`
// pixels away; depth discontinuities give no point).
std::vector<SourcePoint> sample_points(const RgbdFrame& f, const PinholeCamera& K, int stride, int baseline, double zmin,
                                       double zmax, const std::vector<int>& level_stride) {
  std::vector<SourcePoint> out;
  const int W = f.depth.width, H = f.depth.height;
  auto point = [&](int u, int v, Eigen::Vector3f* p) {
    if (u < 0 || v < 0 || u >= W || v >= H) return false;
    const float z = f.depth.at(u, v);
    if (!(z >= zmin && z <= zmax)) return false;
    *p = Eigen::Vector3f(static_cast<float>((u - K.cx) * z / K.fx), static_cast<float>((v - K.cy) * z / K.fy), z);
    return true;
  };
  const int off = stride / 2;
  for (int v = off; v < H; v += stride) {
    for (int u = off; u < W; u += stride) {
      Eigen::Vector3f p, l, r, t, b;
      if (!point(u, v, &p)) continue;
      // Baseline growing with depth: the axial noise grows with z^2, the pixel footprint with z.
      const int B = std::min(4 * baseline, std::max(baseline, static_cast<int>(std::lround(baseline * p.z() / 1.5f))));
      if (!point(u - B, v, &l) || !point(u + B, v, &r) || !point(u, v - B, &t) || !point(u, v + B, &b)) continue;
      const float jump = 0.04f * p.z() * B;  // discontinuity test on both sides
      if (std::abs(l.z() - p.z()) > jump || std::abs(r.z() - p.z()) > jump || std::abs(t.z() - p.z()) > jump ||
          std::abs(b.z() - p.z()) > jump)
        continue;
      Eigen::Vector3f n = (r - l).cross(b - t);
      const float len = n.norm();
      if (!(len > 0)) continue;
      n /= len;
      if (n.dot(p) > 0) n = -n;
      if (std::abs(n.dot(p.normalized())) < 0.15f) continue;  // grazing: unreliable
      int mask = 0;
      for (std::size_t lv = 0; lv < level_stride.size(); ++lv) {
        const int s = std::max(level_stride[lv], stride);
        if ((u - off) % s == 0 && (v - off) % s == 0) mask |= 1 << lv;
      }
      float inten = -1.0f;
      if (!f.color.rgb.empty() && f.color.width == W && f.color.height == H) {
        const std::size_t k = 3 * (static_cast<std::size_t>(v) * W + u);
        inten = grey_of(f.color.rgb.data() + k);
      }
      out.push_back({p, n, mask, inten});
    }
  }
  return out;
}

// Left update rotating about the point c (the camera centre: well conditioned, and the
// Hessian's eigenvalues then mean the same in any world frame): x -> R(w) (x - c) + c + v.
// Depth at the corners and centre of a (2r+1) box around (u, v) all within a tolerance of z.
bool depth_agrees(const DepthImage& d, double u, double v, double z, int r, double tol_m) {
  const int x = static_cast<int>(std::lround(u)), y = static_cast<int>(std::lround(v));
  if (x - r < 0 || y - r < 0 || x + r >= d.width || y + r >= d.height) return false;
  const float tol = static_cast<float>(tol_m + 0.01 * z * z);
  const int dx[5] = {0, -r, r, -r, r}, dy[5] = {0, -r, -r, r, r};
  for (int k = 0; k < 5; ++k) {
    const float zz = d.at(x + dx[k], y + dy[k]);
    if (!(std::abs(zz - static_cast<float>(z)) < tol)) return false;
  }
  return true;
}

Eigen::Isometry3d exp_update(const Eigen::Matrix<double, 6, 1>& d, const Eigen::Isometry3d& T, const Eigen::Vector3d& c) {
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  D.linear() = so3_exp(d.head<3>());
  D.translation() = c - D.linear() * c + d.tail<3>();
  Eigen::Isometry3d out = D * T;
  out.linear() = orthonormalize(out.linear());
  return out;
}

double rotation_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return rotation_angle_between(a.linear(), b.linear()) * 180.0 / M_PI;
}

// Structural yaw from a frame's vertical surfaces. The normals alone are too noisy (a few degrees
// each at 3-5 m; a mean gated around the prediction then stays biased towards it), so the
// points decide: those whose world normal (at T) lies within max_tilt_rad of horizontal and
// within 15 degrees of one of the reference's two horizontal axes are grouped by that axis and
// their offset along it (15 cm bins: one wall, one cabinet face; bins whose lines coincide are
// one plane, whose points are then those near its line), and each group's horizontal line - its
// principal direction, total least squares - measures its rotation against the axis. With
// `walls`, only planes bounding the space seen count. LineFits scattered across their line by more than 1.5x the depth noise (no plane) or
// turned by more than twice manhattan_gate_rad (a face askew) are dropped; the rest are
// combined weighted by points x spread^2 / scatter^2 (the slope's information), those more than
// 0.5 degrees from the weighted median left out.
// A wall's horizontal line in the reference's axes: across = mc + slope (along - ma), where
// "across" is the coordinate along `axis` (0: x, 1: y); side +1: the wall faces +axis (it bounds the
// space on the low side), -1: it faces -axis.
struct WallLine {
  int axis = 0, side = 1;
  double ma = 0, mc = 0, slope = 0;
};
struct StructuralYaw {
  double offset_rad = 0.0;   // rotation of the frame's structure against the reference, at R
  int points = 0;            // in the groups used
  double information = 0.0;  // 1 / rad^2: the slopes' information (independent points), summed
  std::vector<WallLine> walls;  // with the extent: every wall that passed the plane tests
};
// The space seen so far in the reference's axes: per axis the lowest and highest coordinate
// that more than a few points of a frame reach (robust quantiles per frame, extremes over frames).
struct SeenExtent {
  std::array<float, 2> lo{std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
  std::array<float, 2> hi{std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest()};
};
constexpr double kWallMargin = 0.3;     // m: a wall's points reach at most this beyond the extent
constexpr double kExtentRange = 7.0;    // m: points further than this are too noisy for the extent
constexpr double kExtentQuantile = 0.005;
void update_extent(const RgbdFrame& f, const PinholeCamera& K, const Eigen::Isometry3d& T, double ref, double zmin,
                   SeenExtent* e) {
  const Eigen::Matrix3d Rz = so3_exp({0, 0, -ref});
  const Eigen::Matrix3f A = (Rz * T.linear()).cast<float>();
  const Eigen::Vector3f t = (Rz * T.translation()).cast<float>();
  std::array<std::vector<float>, 2> c;
  const int W = f.depth.width, H = f.depth.height;
  for (int v = 2; v < H; v += 4)
    for (int u = 2; u < W; u += 4) {
      const float z = f.depth.at(u, v);
      if (!(z >= zmin && z <= kExtentRange)) continue;
      const Eigen::Vector3f p = A * K.backproject(Eigen::Vector2d(u, v), z).cast<float>() + t;
      c[0].push_back(p.x());
      c[1].push_back(p.y());
    }
  if (c[0].size() < 200) return;
  const std::size_t k = static_cast<std::size_t>(kExtentQuantile * c[0].size());
  for (int a = 0; a < 2; ++a) {
    std::vector<float>& v = c[a];
    std::nth_element(v.begin(), v.begin() + k, v.end());
    e->lo[a] = std::min(e->lo[a], v[k]);
    std::nth_element(v.begin(), v.end() - 1 - k, v.end());
    e->hi[a] = std::max(e->hi[a], v[v.size() - 1 - k]);
  }
}
// Points along a horizontal line, accumulated for a total least-squares fit.
struct LineFit {
  double n = 0, sa = 0, sc = 0, saa = 0, scc = 0, sac = 0, s2 = 0, sn = 0;
  void add(double along, double across, double sigma, double normal) {
    n += 1;
    sa += along;
    sc += across;
    saa += along * along;
    scc += across * across;
    sac += along * across;
    s2 += sigma * sigma;
    sn += normal;
  }
  // Total least squares: centroid, the principal direction's angle against the "along" axis,
  // the variance along and the variance across the line.
  void fit(double* ma, double* mc, double* theta, double* along2, double* perp2) const {
    *ma = sa / n;
    *mc = sc / n;
    const double caa = saa / n - *ma * *ma, ccc = scc / n - *mc * *mc, cac = sac / n - *ma * *mc;
    *theta = 0.5 * std::atan2(2.0 * cac, caa - ccc);
    const double root = std::sqrt(0.25 * (caa - ccc) * (caa - ccc) + cac * cac);
    *along2 = 0.5 * (caa + ccc) + root;
    *perp2 = std::max(0.0, 0.5 * (caa + ccc) - root);
  }
};

StructuralYaw structural_yaw(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& T, int mask, double ref,
                             const TrackerConfig& cfg, const SeenExtent* walls = nullptr) {
  constexpr double kNormalGate = 0.26;  // 15 deg: the normals' noise
  constexpr double kPlaneBin = 0.15;    // m
  constexpr int kMinLineFit = 40;
  constexpr double kMinSpread = 0.2;    // m, standard deviation along the line
  constexpr double kOutlier = 0.0087;   // 0.5 deg
  constexpr double kMaxScatter = 1.5;   // x the depth noise model's sigma
  constexpr double kMergeGap = 0.08;    // m: lines of two bins closer than this are one plane
  constexpr double kWindow = 3.0;       // x a point's depth noise sigma: its distance to its line
  const Eigen::Matrix3d Rz = so3_exp({0, 0, -ref});  // world -> reference axes
  const Eigen::Matrix3f A = (Rz * T.linear()).cast<float>();
  const Eigen::Vector3f t = (Rz * T.translation()).cast<float>();
  const float max_z = static_cast<float>(std::sin(cfg.manhattan_max_tilt_rad));
  const float axis_cos = static_cast<float>(std::cos(kNormalGate));
  struct Pt {
    float along, across, sigma, normal;
    int axis;
  };
  // Pass 1: the points near the axes, binned by axis and offset; each bin's line.
  std::vector<Pt> pts;
  std::unordered_map<std::int64_t, LineFit> bins;
  for (const SourcePoint& s : src) {
    if (!(s.level_mask & mask)) continue;
    const Eigen::Vector3f n = A * s.n;
    if (std::abs(n.z()) > max_z) continue;
    const int axis = std::abs(n.x()) >= axis_cos ? 0 : std::abs(n.y()) >= axis_cos ? 1 : -1;
    if (axis < 0) continue;
    const Eigen::Vector3f p = A * s.p + t;
    const float sigma = static_cast<float>(cfg.noise_floor_m + cfg.noise_coeff_per_m * s.p.z() * s.p.z());
    pts.push_back({p(1 - axis), p(axis), sigma, n(axis), axis});
    const std::int64_t bin = static_cast<std::int64_t>(std::floor(p(axis) / kPlaneBin));
    bins[bin * 2 + axis].add(p(1 - axis), p(axis), sigma, n(axis));
  }
  struct Line {
    int axis;
    double ma, mc, slope, n;
  };
  std::vector<Line> lines;
  for (const auto& [key, g] : bins) {
    if (g.n < kMinLineFit) continue;
    double ma, mc, theta, along2, perp2;
    g.fit(&ma, &mc, &theta, &along2, &perp2);
    lines.push_back({static_cast<int>(key & 1), ma, mc, std::tan(theta), g.n});
  }
  // One plane whose points straddle a bin boundary is two bins: merged into the larger one's line
  // (the cut would truncate the noise of its far end and turn the line towards the axis).
  std::sort(lines.begin(), lines.end(), [](const Line& a, const Line& b) { return a.n > b.n; });
  std::vector<Line> planes;
  for (const Line& l : lines) {
    bool merged = false;
    for (const Line& q : planes)
      merged = merged || (q.axis == l.axis && std::abs(q.mc + q.slope * (l.ma - q.ma) - l.mc) < kMergeGap);
    if (!merged) planes.push_back(l);
  }
  // Pass 2: each plane's points are those within kWindow sigma of its line, whatever their bin.
  std::vector<LineFit> groups(planes.size());
  for (const Pt& q : pts) {
    int best = -1;
    double best_d = 0.0;
    for (std::size_t k = 0; k < planes.size(); ++k) {
      const Line& l = planes[k];
      if (l.axis != q.axis) continue;
      const double d = std::abs(q.across - (l.mc + l.slope * (q.along - l.ma)));
      if (d < kWindow * q.sigma + 0.01 && (best < 0 || d < best_d)) {
        best = static_cast<int>(k);
        best_d = d;
      }
    }
    if (best >= 0) groups[best].add(q.along, q.across, q.sigma, q.normal);
  }
  std::vector<std::array<double, 3>> est;  // offset, weight, points
  std::vector<WallLine> walls_found;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const LineFit& g = groups[k];
    if (g.n < kMinLineFit) continue;
    double ma, mc, theta, caa, perp2;
    g.fit(&ma, &mc, &theta, &caa, &perp2);
    if (caa < kMinSpread * kMinSpread) continue;
    const bool axis_x = planes[k].axis == 0;
    if (walls) {
      // Facing +axis (towards the camera), a wall bounds the space on the low side: nothing seen
      // lies below it. A face with the floor or the room behind it is no wall.
      const int a = axis_x ? 0 : 1;
      const bool bounds = g.sn > 0 ? mc <= walls->lo[a] + kWallMargin : mc >= walls->hi[a] - kWallMargin;
      if (!bounds) continue;
    }
    // A wall facing x (a line along y) turned by d has x = -tan(d) y; one facing y has y = tan(d) x.
    const double d = axis_x ? -theta : theta;
    // Scatter across the line: a plane's is within the depth noise; a curved or cluttered surface
    // (a chair's back, a bin straddling two faces) is no line.
    const double noise2 = g.s2 / g.n;
    if (perp2 > kMaxScatter * kMaxScatter * noise2) continue;
    // A face off the axes by more than twice the gate (a slanted armrest, a table askew) is no
    // measurement of the drift.
    if (std::abs(d) > 2.0 * cfg.manhattan_gate_rad) continue;
    const double w = g.n * caa / std::max(perp2, 1e-6);
    est.push_back({d, w, g.n});
    if (walls) walls_found.push_back({planes[k].axis, g.sn > 0 ? 1 : -1, ma, mc, std::tan(theta)});
  }
  StructuralYaw out;
  out.walls = std::move(walls_found);
  if (est.empty()) return out;
  std::sort(est.begin(), est.end(), [](const auto& a, const auto& b) { return a[0] < b[0]; });
  double wsum = 0.0, half = 0.0, median = est.front()[0];
  for (const auto& e : est) wsum += e[1];
  for (const auto& e : est) {
    half += e[1];
    if (half >= 0.5 * wsum) {
      median = e[0];
      break;
    }
  }
  double num = 0.0, den = 0.0;
  for (const auto& e : est) {
    if (std::abs(e[0] - median) > kOutlier) continue;
    num += e[1] * e[0];
    den += e[1];
    out.points += static_cast<int>(e[2]);
    out.information += e[1];
  }
  out.offset_rad = num / den;
  return out;
}

// A wall's offset along its axis at the camera, from the points near its line whose depth *on
// the line* is at most max_depth, with the line's direction given: the room's axis turned by the
// prediction's yaw error (its estimate yaw_err_rad, variance yaw_var). A short or oblique piece
// of wall fits its own direction badly (the depth noise runs along the rays, not across the
// line), and extrapolated to the camera that error is centimetres; the axis is known to a tenth
// of a degree. Selecting by the line's depth rather than the measured one keeps the noise
// untruncated (a cut on the measured depth drops the far points' positive errors); the points must
// be sampled to beyond max_depth. The window is re-centred on the fitted offset twice. nullopt
// when too few points or too short a piece of wall remain.
struct WallOffset {
  double offset = 0.0;  // m, reference axes, at the camera's along-coordinate
  double var = 0.0;     // m^2: the points' (independent) + the direction's over the lever
  int points = 0;
};
std::optional<WallOffset> wall_offset(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& T, int mask,
                                      double ref, const TrackerConfig& cfg, const WallLine& w, double max_depth,
                                      double yaw_err_rad, double yaw_var) {
  constexpr double kNormalGate = 0.26;  // 15 deg, as the structural yaw's
  constexpr double kWindow = 3.0;       // x the depth noise's sigma at the line's depth
  constexpr int kMinPoints = 60;
  constexpr double kMinSpread = 0.3;    // m, standard deviation along the line
  constexpr int kPasses = 3;
  const Eigen::Matrix3d Rz = so3_exp({0, 0, -ref});
  const Eigen::Matrix3f A = (Rz * T.linear()).cast<float>();
  const Eigen::Vector3f t = (Rz * T.translation()).cast<float>();
  const float max_z = static_cast<float>(std::sin(cfg.manhattan_max_tilt_rad));
  const float axis_cos = static_cast<float>(std::cos(kNormalGate));
  const int a = w.axis, b = 1 - w.axis;
  // A wall facing x (a line along y) turned by d has x = -tan(d) y; one facing y has y = tan(d) x.
  const double slope = a == 0 ? -std::tan(yaw_err_rad) : std::tan(yaw_err_rad);
  struct Pt {
    double along, across, sigma;
  };
  const double mc0 = w.mc + w.slope * (t(b) - w.ma);  // the search line at the camera
  std::vector<Pt> pts;
  for (const SourcePoint& s : src) {
    if (!(s.level_mask & mask)) continue;
    const Eigen::Vector3f n = A * s.n;
    if (std::abs(n.z()) > max_z || n(a) * w.side < axis_cos) continue;
    const Eigen::Vector3f p = A * s.p + t;
    const double dc = p(a) - t(a), da = p(b) - t(b);
    const double denom = dc - slope * da;
    if (std::abs(denom) < 1e-6) continue;
    const double k = (mc0 - t(a)) / denom;              // the ray's scale to the line
    const double z_line = k * s.p.z();
    if (!(k > 0) || z_line > max_depth) continue;
    const double d = p(a) - (w.mc + w.slope * (p(b) - w.ma));
    const double sigma = cfg.noise_floor_m + cfg.noise_coeff_per_m * z_line * z_line;
    if (std::abs(d) > 2.0 * kWindow * sigma + 0.05) continue;  // loose first window
    pts.push_back({p(b) - t(b), p(a) - slope * (p(b) - t(b)), sigma});
  }
  // The offset at the camera is each point's across-coordinate moved along the known direction.
  double offset = mc0;
  double n = 0, sa = 0, saa = 0, sr = 0, srr = 0;
  for (int pass = 0; pass < kPasses; ++pass) {
    n = sa = saa = sr = srr = 0;
    for (const Pt& q : pts) {
      const double r = q.across - offset;
      if (std::abs(r) > kWindow * q.sigma + 0.01) continue;
      n += 1;
      sa += q.along;
      saa += q.along * q.along;
      sr += r;
      srr += r * r;
    }
    if (n < kMinPoints) return std::nullopt;
    offset += sr / n;
  }
  const double ma = sa / n, along2 = saa / n - ma * ma;
  if (along2 < kMinSpread * kMinSpread) return std::nullopt;
  WallOffset o;
  o.offset = offset;
  const double scatter2 = std::max(0.0, srr / n - (sr / n) * (sr / n));
  o.var = scatter2 / n + ma * ma * yaw_var;
  o.points = static_cast<int>(n);
  return o;
}

}  // namespace

struct Tracker::Impl {
  TrackerConfig cfg;
  // Surfels in a voxel hash, grouped in blocks of 16^3 voxels so that rendering visits only the
  // blocks inside the predicted view (the model of a whole room has millions of surfels).
  std::unordered_map<std::uint64_t, std::uint32_t> model;  // voxel key -> surfel index
  std::vector<Surfel> surfels;
  struct Block {
    Eigen::Vector3f centre;
    std::vector<std::uint32_t> ids;
  };
  std::unordered_map<std::uint64_t, Block> blocks;
  static constexpr int kBlockVoxels = 16;
  int frames = 0, fallbacks = 0, odometry_only = 0, manhattan_frames = 0;
  std::optional<double> manhattan_ref;  // world yaw of the structure's axes, modulo 90 degrees
  SeenExtent seen;                      // walls only: the space seen, in the axes of manhattan_ref
  double yaw_var = 0.0;                 // Kalman weighting: the estimate's yaw variance (rad^2)
  // Structural position (walls' offsets).
  // Per axis of the reference a small Kalman filter over the camera's coordinate and the two
  // walls' (low side, high side) with their covariance: a wall first seen after the estimate
  // drifted is correlated with it, so later measurements do not pull the wall after the camera.
  struct WallFilter {
    Eigen::Vector3d x = Eigen::Vector3d::Zero();  // camera, wall facing +axis, wall facing -axis
    Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
    std::array<bool, 3> has{true, false, false};
  };
  std::array<WallFilter, 2> wall_filter;
  int wall_position_frames = 0;
  std::optional<Eigen::Isometry3d> last_T, prev_T, last_odom;
  double last_t = 0, prev_t = 0;

  // Reference rendering of the model at a pose.
  struct Reference {
    int W = 0, H = 0;
    double fx = 0, fy = 0, cx = 0, cy = 0;
    std::vector<int> idx;            // surfel index per pixel, -1 none
    std::vector<Eigen::Vector3f> p, n;  // world
    std::vector<float> intensity;
  };

  // The structural yaw reference from a frame at T: the peak of its vertical normals' directions
  // (modulo 90 degrees), when enough of them agree.
  void set_manhattan_reference(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& T, int mask,
                               const RgbdFrame& frame, const PinholeCamera& K) {
    if (cfg.manhattan_sigma_rad <= 0 || manhattan_ref) return;
    std::vector<Eigen::Vector3f> n;
    const Eigen::Matrix3f R = T.linear().cast<float>();
    for (const SourcePoint& s : src)
      if (s.level_mask & mask) n.push_back(R * s.n);
    const NormalYaw peak = dominant_normal_yaw(n, cfg.manhattan_max_tilt_rad, 0.035, 0.0);
    if (peak.normals == 0) return;
    double ref = peak.yaw_rad;
    StructuralYaw y;
    for (int it = 0; it < 3; ++it) {  // re-centre the axes' gates on the lines found
      SeenExtent e;
      if (cfg.manhattan_walls_only) update_extent(frame, K, T, ref, cfg.min_range_m, &e);
      y = structural_yaw(src, T, mask, ref, cfg, cfg.manhattan_walls_only ? &e : nullptr);
      if (y.points < cfg.manhattan_min_normals) return;
      ref += y.offset_rad;
    }
    manhattan_ref = ref;
    if (cfg.manhattan_walls_only) update_extent(frame, K, T, ref, cfg.min_range_m, &seen);
  }

  void fuse(const std::vector<SourcePoint>& pts, const Eigen::Isometry3d& T) {
    const float inv = static_cast<float>(1.0 / cfg.model_voxel_m);
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    const float vox = static_cast<float>(cfg.model_voxel_m);
    for (const auto& s : pts) {
      const Eigen::Vector3f p = R * s.p + t, n = R * s.n;
      // Merge along the viewing ray into an existing surfel of the same surface within the depth
      // noise (otherwise noisy depth builds a slab of surfels several voxels thick, whose front the
      // rendering would pick: a bias towards the camera that the fusion then feeds back).
      const float z = s.p.z();
      const float sigma = static_cast<float>(cfg.noise_floor_m + cfg.noise_coeff_per_m * z * z);
      const Eigen::Vector3f ray = (p - t).normalized();
      const int steps = std::min(4, static_cast<int>(2.0f * sigma / vox));
      std::uint32_t merge = std::numeric_limits<std::uint32_t>::max();
      for (int k = 1; k <= steps && merge == std::numeric_limits<std::uint32_t>::max(); ++k) {
        for (const float sgn : {-1.0f, 1.0f}) {
          const auto f = model.find(voxel_key(p + sgn * k * vox * ray, inv));
          if (f == model.end()) continue;
          const Surfel& c = surfels[f->second];
          if (c.n.dot(n) > 0.7f && std::abs(c.n.dot(p - c.p)) < 2.0f * sigma) {
            merge = f->second;
            break;
          }
        }
      }
      const std::uint64_t key = voxel_key(p, inv);
      const bool voxel_empty = model.find(key) == model.end();
      if (voxel_empty && merge != std::numeric_limits<std::uint32_t>::max()) {
        update(surfels[merge], p, n, s.intensity);
        continue;
      }
      if (voxel_empty && cfg.mature_guard_m > 0 && near_frozen_surface(p, n, ray, inv)) continue;
      const auto [it, inserted] = model.try_emplace(key, static_cast<std::uint32_t>(surfels.size()));
      if (inserted) {
        surfels.emplace_back();
        const float binv = inv / kBlockVoxels;
        const std::uint64_t bk = voxel_key(p, binv);
        auto [bit, bnew] = blocks.try_emplace(bk);
        if (bnew) {
          const float bs = 1.0f / binv;
          bit->second.centre = Eigen::Vector3f((std::floor(p.x() * binv) + 0.5f) * bs, (std::floor(p.y() * binv) + 0.5f) * bs,
                                               (std::floor(p.z() * binv) + 0.5f) * bs);
        }
        bit->second.ids.push_back(it->second);
      }
      update(surfels[it->second], p, n, s.intensity);
    }
  }

  // A frozen surfel of the same orientation within mature_guard_m along the ray: the point
  // belongs to a surface the model already has, seen from a pose that has drifted off it. A new
  // surfel there would be a second copy of the surface that the rendering then mixes with the
  // first, and registration would follow the drift instead of pulling it back.
  bool near_frozen_surface(const Eigen::Vector3f& p, const Eigen::Vector3f& n, const Eigen::Vector3f& ray, float inv) const {
    const float vox = static_cast<float>(cfg.model_voxel_m);
    const int steps = static_cast<int>(std::ceil(cfg.mature_guard_m / cfg.model_voxel_m));
    for (int k = 1; k <= steps; ++k)
      for (const float sgn : {-1.0f, 1.0f}) {
        const auto f = model.find(voxel_key(p + sgn * k * vox * ray, inv));
        if (f == model.end()) continue;
        const Surfel& c = surfels[f->second];
        if (c.w >= static_cast<float>(cfg.max_surfel_weight) && c.n.dot(n) > 0.7f) return true;
      }
    return false;
  }

  // Running averages; a surfel seen max_surfel_weight times is frozen, so the model does not
  // follow the poses it is used to estimate (slow drift through fusion feedback).
  void update(Surfel& m, const Eigen::Vector3f& p, const Eigen::Vector3f& n, float intensity) const {
    const float w = m.w;
    if (w >= static_cast<float>(cfg.max_surfel_weight)) return;
    m.p = (m.p * w + p) / (w + 1);
    const Eigen::Vector3f nn = m.n * w + n;
    if (nn.norm() > 1e-6f) m.n = nn.normalized();
    m.w = w + 1;
    if (intensity >= 0) m.intensity = m.intensity < 0 ? intensity : (m.intensity * w + intensity) / (w + 1);
  }

  Reference render(const PinholeCamera& K, const Eigen::Isometry3d& T) const {
    Reference r;
    const double ds = std::max(1, cfg.reference_downsample);
    const double bw = K.width / ds, bh = K.height / ds;
    r.W = static_cast<int>(std::ceil(bw * (1 + 2 * cfg.reference_margin)));
    r.H = static_cast<int>(std::ceil(bh * (1 + 2 * cfg.reference_margin)));
    r.fx = K.fx / ds;
    r.fy = K.fy / ds;
    r.cx = K.cx / ds + bw * cfg.reference_margin;
    r.cy = K.cy / ds + bh * cfg.reference_margin;
    r.idx.assign(static_cast<std::size_t>(r.W) * r.H, -1);
    std::vector<float> zbuf(r.idx.size(), std::numeric_limits<float>::infinity()), wbuf(r.idx.size(), 0.0f);
    const Eigen::Isometry3d Tinv = T.inverse();
    const Eigen::Matrix3f R = Tinv.linear().cast<float>();
    const Eigen::Vector3f t = Tinv.translation().cast<float>();
    const float vox = static_cast<float>(cfg.model_voxel_m);
    // Conservative culling of whole blocks against the extended view's side planes and range.
    const float rb = static_cast<float>(0.5 * std::sqrt(3.0) * cfg.model_voxel_m * kBlockVoxels) + 0.05f;
    const float xmin = static_cast<float>(-r.cx / r.fx), xmax = static_cast<float>((r.W - r.cx) / r.fx);
    const float ymin = static_cast<float>(-r.cy / r.fy), ymax = static_cast<float>((r.H - r.cy) / r.fy);
    auto plane_ok = [rb](float a, float b, const Eigen::Vector3f& c, bool x) {  // a*coord + b*z >= -rb*|n|
      const float coord = x ? c.x() : c.y();
      return a * coord + b * c.z() >= -rb * std::sqrt(a * a + b * b);
    };
    std::vector<const Block*> visible;
    for (const auto& [bk, b] : blocks) {
      const Eigen::Vector3f c = R * b.centre + t;
      if (c.z() < -rb || c.z() > cfg.max_range_m + 0.5 + rb) continue;
      if (!plane_ok(1, -xmin, c, true) || !plane_ok(-1, xmax, c, true) || !plane_ok(1, -ymin, c, false) ||
          !plane_ok(-1, ymax, c, false))
        continue;
      visible.push_back(&b);
    }
    for (const Block* b : visible)
    for (std::uint32_t sid : b->ids) {
      const Surfel& s = surfels[sid];
      const Eigen::Vector3f c = R * s.p + t;
      if (c.z() < cfg.min_range_m * 0.5 || c.z() > cfg.max_range_m + 0.5) continue;
      if ((R * s.n).dot(c) > 0) continue;  // back-facing
      const double u = r.fx * c.x() / c.z() + r.cx, v = r.fy * c.y() / c.z() + r.cy;
      if (u < -2 || v < -2 || u > r.W + 1 || v > r.H + 1) continue;
      const int rad = std::min(3, static_cast<int>(0.5 * vox * r.fx / c.z()));
      const float tol = static_cast<float>(2.0 * (cfg.noise_floor_m + cfg.noise_coeff_per_m * c.z() * c.z()));
      int id = -1;
      for (int dv = -rad; dv <= rad; ++dv) {
        const int y = static_cast<int>(std::floor(v)) + dv;
        if (y < 0 || y >= r.H) continue;
        for (int du = -rad; du <= rad; ++du) {
          const int x = static_cast<int>(std::floor(u)) + du;
          if (x < 0 || x >= r.W) continue;
          const std::size_t k = static_cast<std::size_t>(y) * r.W + x;
          // Nearest surface wins; within the depth noise the better-averaged surfel does.
          const bool nearer = c.z() < zbuf[k] - tol;
          const bool better = !nearer && c.z() < zbuf[k] + tol && s.w > wbuf[k];
          if (nearer || better) {
            wbuf[k] = s.w;
            if (id < 0) {
              id = static_cast<int>(r.p.size());
              r.p.push_back(s.p);
              r.n.push_back(s.n);
              r.intensity.push_back(s.intensity);
            }
            zbuf[k] = c.z();
            r.idx[k] = id;
          }
        }
      }
    }
    return r;
  }

  // Share of the frame's points (finest level) that lie clearly in front of the rendered model
  // surface at the estimated pose - where the map has seen free space. A frame of another
  // scene whose floor happens to fit still contradicts the map there.
  double free_space_violation(const std::vector<SourcePoint>& src, const Reference& ref, const Eigen::Isometry3d& T_ref,
                              const Eigen::Isometry3d& T, int mask) const {
    const Eigen::Isometry3f Tc = (T_ref.inverse() * T).cast<float>();
    const Eigen::Isometry3f Tref_inv = T_ref.inverse().cast<float>();
    int with_model = 0, in_front = 0;
    for (const auto& s : src) {
      if (!(s.level_mask & mask)) continue;
      const Eigen::Vector3f c = Tc * s.p;
      if (c.z() <= 0.05f) continue;
      const int u = static_cast<int>(std::lround(ref.fx * c.x() / c.z() + ref.cx));
      const int v = static_cast<int>(std::lround(ref.fy * c.y() / c.z() + ref.cy));
      if (u < 0 || v < 0 || u >= ref.W || v >= ref.H) continue;
      const int id = ref.idx[static_cast<std::size_t>(v) * ref.W + u];
      if (id < 0) continue;
      const float z_model = (Tref_inv * ref.p[id]).z();
      const float sigma = static_cast<float>(cfg.noise_floor_m + cfg.noise_coeff_per_m * z_model * z_model);
      ++with_model;
      if (c.z() < z_model - std::max(0.1f, 3.0f * sigma)) ++in_front;
    }
    return with_model > 0 ? static_cast<double>(in_front) / with_model : 0.0;
  }

  struct IcpOutcome {
    Eigen::Isometry3d T;
    int inliers = 0, valid = 0, iterations = 0;
    double rmse = 0, min_eig = 0, wsum = 0;
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  };

  IcpOutcome icp(const std::vector<SourcePoint>& src, const Reference& ref, const Eigen::Isometry3d& T_ref,
                 const Eigen::Isometry3d& T0, const GreyImage& grey, const PinholeCamera& K,
                 const DepthImage& frame_depth, const Eigen::Isometry3d* prior,
                 const double* manhattan_offset_at_ref = nullptr, double manhattan_sigma_rad = 0.0) const {
    // manhattan_sigma_rad: the structural yaw's sigma this frame (used with manhattan_offset_at_ref).
    IcpOutcome o;
    // Photometric points: every k-th visible model surfel with an intensity.
    std::vector<int> photo;
    if (!grey.empty() && cfg.photometric_weight > 0) {
      const std::size_t step = std::max<std::size_t>(1, ref.p.size() / std::max(1, cfg.photometric_points));
      for (std::size_t k = 0; k < ref.p.size(); k += step)
        if (ref.intensity[k] >= 0) photo.push_back(static_cast<int>(k));
    }
    float offset = 0.0f;  // brightness change (auto exposure), re-estimated every iteration
    const double s_geo = cfg.noise_floor_m + cfg.noise_coeff_per_m;
    const double w_photo = cfg.photometric_weight * (s_geo * s_geo) / (cfg.photometric_sigma * cfg.photometric_sigma);
    o.T = T0;
    o.valid = static_cast<int>(src.size());
    const Eigen::Isometry3d Tref_inv = T_ref.inverse();
    const int levels = static_cast<int>(cfg.gate_m.size());
    for (int lv = 0; lv < levels; ++lv) {
      const double gate = cfg.gate_m[lv];
      const int R = cfg.level_search_radius[std::min<std::size_t>(lv, cfg.level_search_radius.size() - 1)];
      const bool last = lv == levels - 1;
      for (int it = 0; it < cfg.iterations_per_level; ++it) {
        Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
        Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
        const Eigen::Matrix3f Rw = o.T.linear().cast<float>();
        const Eigen::Vector3f tw = o.T.translation().cast<float>();
        const Eigen::Isometry3f Tc = (Tref_inv * o.T).cast<float>();  // source camera -> reference camera
        const Eigen::Vector3d c0 = o.T.translation();
        int n_in = 0;
        double sse = 0, wsum = 0;
        for (const auto& s : src) {
          if (!(s.level_mask & (1 << lv))) continue;
          const Eigen::Vector3f c = Tc * s.p;
          if (c.z() <= 0.05f) continue;
          const int u0 = static_cast<int>(std::lround(ref.fx * c.x() / c.z() + ref.cx));
          const int v0 = static_cast<int>(std::lround(ref.fy * c.y() / c.z() + ref.cy));
          const Eigen::Vector3f w = Rw * s.p + tw, nw = Rw * s.n;
          int best = -1;
          float best_d2 = static_cast<float>(gate * gate);
          for (int dv = -R; dv <= R; ++dv) {
            const int y = v0 + dv;
            if (y < 0 || y >= ref.H) continue;
            for (int du = -R; du <= R; ++du) {
              const int x = u0 + du;
              if (x < 0 || x >= ref.W) continue;
              const int id = ref.idx[static_cast<std::size_t>(y) * ref.W + x];
              if (id < 0) continue;
              const float d2 = (ref.p[id] - w).squaredNorm();
              if (d2 < best_d2 && ref.n[id].dot(nw) > 0.6f) {
                best_d2 = d2;
                best = id;
              }
            }
          }
          if (best < 0) continue;
          const Eigen::Vector3d n = ref.n[best].cast<double>();
          const Eigen::Vector3d wd = w.cast<double>();
          const double r = n.dot(wd - ref.p[best].cast<double>());
          // Axial noise of a Kinect-like sensor grows with z^2: weight 1/sigma^2 (relative to 1 m), and
          // the Tukey cut-off is never tighter than 3 sigma.
          // Depth of the matched model point, not of the noisy measurement: weights from the
          // measured depth favour points measured too close (a bias of about 4 sigma^2 / z).
          const double z = std::max(0.1, static_cast<double>((ref.p[best] - tw).dot(Rw.col(2))));
          const double sigma = cfg.noise_floor_m + cfg.noise_coeff_per_m * z * z;
          const double c_t = std::max(gate * 0.5, 3.0 * sigma);
          if (std::abs(r) >= c_t) continue;
          const double k = 1.0 - (r / c_t) * (r / c_t);
          const double s1 = cfg.noise_floor_m + cfg.noise_coeff_per_m;
          const double wt = k * k * (s1 * s1) / (sigma * sigma);  // Tukey x inverse variance
          Eigen::Matrix<double, 6, 1> J;
          J.head<3>() = (wd - c0).cross(n);
          J.tail<3>() = n;
          H.noalias() += wt * J * J.transpose();
          g.noalias() += wt * r * J;
          ++n_in;
          sse += r * r;
          wsum += wt;
        }
        if (lv >= cfg.photometric_from_level && !photo.empty()) {
          const Eigen::Isometry3d Tinv = o.T.inverse();
          const Eigen::Matrix3d Rt = Tinv.linear();
          const double huber = 2.0 * cfg.photometric_sigma;
          double off_sum = 0;
          int off_n = 0;
          for (int k : photo) {
            const Eigen::Vector3d q = ref.p[k].cast<double>();
            const Eigen::Vector3d pc = Tinv * q;
            if (pc.z() < cfg.min_range_m) continue;
            const double u = K.fx * pc.x() / pc.z() + K.cx, v = K.fy * pc.y() / pc.z() + K.cy;
            float I, gx, gy;
            if (!grey.sample(u, v, &I, &gx, &gy)) continue;
            // Same surface, away from occlusion boundaries: the frame's depth around the
            // projection (the blur's support) must agree with the surfel's depth; at a silhouette
            // the blurred grey mixes in a background that moves with parallax.
            if (!depth_agrees(frame_depth, u, v, pc.z(), cfg.photometric_blur_px + 1, cfg.photometric_depth_tolerance_m)) continue;
            if (gx * gx + gy * gy < cfg.photometric_min_gradient * cfg.photometric_min_gradient) continue;
            const double r = I - ref.intensity[k] - offset;
            off_sum += I - ref.intensity[k];
            ++off_n;
            const double ar = std::abs(r);
            if (ar > 4 * huber) continue;  // occlusion, specularity: not the same surface point
            const double hw = ar <= huber ? 1.0 : huber / ar;
            const double iz = 1.0 / pc.z();
            Eigen::RowVector3d Jp(gx * K.fx * iz, gy * K.fy * iz, -(gx * K.fx * pc.x() + gy * K.fy * pc.y()) * iz * iz);
            Eigen::Matrix<double, 1, 6> J;
            J.head<3>() = Jp * Rt * skew(q - c0);
            J.tail<3>() = -Jp * Rt;
            const double wt = w_photo * hw;
            H.noalias() += wt * J.transpose() * J;
            g.noalias() += wt * r * J.transpose();
          }
          if (off_n > 20) offset = static_cast<float>(off_sum / off_n);
        }
        // With an odometry prior: degeneracy-aware update (Zhang, Kaess & Singh 2016). Directions
        // the geometry barely constrains (a wall and the floor: sliding along their corner line)
        // take the prediction's value instead of whatever the noise would make of them.
        Eigen::Matrix<double, 6, 6> P_deg = Eigen::Matrix<double, 6, 6>::Zero();
        Eigen::Matrix<double, 6, 6> H_solve = H;
        Eigen::Matrix<double, 6, 1> g_solve = g;
        Eigen::Matrix<double, 6, 1> dp = Eigen::Matrix<double, 6, 1>::Zero();
        // Planar correction: only the yaw (index 2) and x, y (3, 4) of the update are free; the
        // other rows and columns are cut out of the system and their update is zero.
        const bool planar = prior && cfg.planar_correction;
        if (planar) {
          for (int a : {0, 1, 5}) {
            H_solve.row(a).setZero();
            H_solve.col(a).setZero();
            g_solve(a) = 0;
          }
        }
        if (prior && wsum > 0) {
          dp.head<3>() = so3_log(prior->linear() * o.T.linear().transpose());
          dp.tail<3>() = prior->translation() - o.T.translation();
          if (planar) dp(0) = dp(1) = dp(5) = 0;
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(H_solve / wsum);
          for (int e = 0; e < 6; ++e)
            if (es.eigenvalues()(e) < cfg.degenerate_eigen_with_prior)
              P_deg += es.eigenvectors().col(e) * es.eigenvectors().col(e).transpose();
          // The points' errors are not independent (the model and the noise model are imperfect):
          // their information counts as at most prior_effective_points points' against the prior.
          if (cfg.prior_effective_points > 0 && n_in > cfg.prior_effective_points) {
            const double k = static_cast<double>(cfg.prior_effective_points) / n_in;
            H_solve *= k;
            g_solve *= k;
          }
          Eigen::Matrix<double, 6, 1> lam;
          const double kr = s_geo / cfg.prior_sigma_rad, kt = s_geo / cfg.prior_sigma_m;
          lam << kr * kr, kr * kr, kr * kr, kt * kt, kt * kt, kt * kt;
          H_solve.diagonal() += lam;
          g_solve -= lam.cwiseProduct(dp);
          if (manhattan_offset_at_ref) {
            // Structural yaw: the offset measured at T_ref moves with the yaw turned since; the
            // update about the world's vertical (index 2) should cancel it.
            const Eigen::Matrix3d M = o.T.linear() * T_ref.linear().transpose();
            const double offset = *manhattan_offset_at_ref + std::atan2(M(1, 0), M(0, 0));
            const double km = s_geo / manhattan_sigma_rad;
            H_solve(2, 2) += km * km;
            g_solve(2) += km * km * offset;
          }
          if (P_deg.squaredNorm() > 0) {
            const Eigen::Matrix<double, 6, 6> P_ok = Eigen::Matrix<double, 6, 6>::Identity() - P_deg;
            const double big = 1e3 * std::max(1.0, H.diagonal().maxCoeff());
            H_solve = P_ok * H_solve * P_ok + big * P_deg;
            g_solve = P_ok * g_solve - big * (P_deg * dp);
          }
        }
        o.iterations++;
        if (n_in < 6) {
          o.inliers = n_in;
          return o;
        }
        Eigen::Matrix<double, 6, 6> A = H_solve;
        A.diagonal().array() += 1e-6 * std::max(1.0, H.diagonal().maxCoeff());
        Eigen::Matrix<double, 6, 1> d = -A.ldlt().solve(g_solve);
        if (planar) d(0) = d(1) = d(5) = 0;
        if (!d.allFinite()) return o;
        o.T = exp_update(d, o.T, c0);
        if (last) {
          o.inliers = n_in;
          o.rmse = std::sqrt(sse / n_in);
          o.H = H;
          o.wsum = wsum;
        }
        if (d.norm() < cfg.convergence) break;
      }
    }
    if (o.inliers > 0) {  // information of the last linearisation at the finest level
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(o.H / std::max(o.wsum, 1e-12));
      o.min_eig = es.eigenvalues()(0);
    }
    return o;
  }
};

Tracker::Tracker(const TrackerConfig& config) : impl_(std::make_unique<Impl>()) { impl_->cfg = config; }
Tracker::~Tracker() = default;
std::size_t Tracker::model_size() const { return impl_->model.size(); }
int Tracker::frames() const { return impl_->frames; }
int Tracker::fallbacks() const { return impl_->fallbacks; }
int Tracker::odometry_only() const { return impl_->odometry_only; }
int Tracker::manhattan_frames() const { return impl_->manhattan_frames; }
int Tracker::wall_position_frames() const { return impl_->wall_position_frames; }
const TrackerConfig& Tracker::config() const { return impl_->cfg; }

TrackResult Tracker::track(const RgbdFrame& frame, const PinholeCamera& K, const std::optional<Eigen::Isometry3d>& odom,
                           const std::optional<Eigen::Isometry3d>& initial) {
  Impl& m = *impl_;
  const TrackerConfig& c = m.cfg;
  TrackResult res;
  ++m.frames;
  int finest = c.pixel_stride;
  const std::vector<SourcePoint> src = sample_points(frame, K, finest, c.normal_baseline_px, c.min_range_m, c.max_range_m, c.level_stride);
  const std::vector<SourcePoint>& structure = src;
  const int finest_mask = 1 << (static_cast<int>(c.gate_m.size()) - 1);
  for (const auto& s : src) res.valid_points += (s.level_mask & finest_mask) ? 1 : 0;

  auto commit = [&](const Eigen::Isometry3d& T) {
    m.prev_T = m.last_T;
    m.prev_t = m.last_t;
    m.last_T = T;
    m.last_t = frame.timestamp_s;
    if (odom) m.last_odom = *odom;
  };

  if (!m.last_T) {  // first frame
    const Eigen::Isometry3d T0 = initial ? *initial : odom ? *odom : Eigen::Isometry3d::Identity();
    res.T_world_camera = res.T_predicted = T0;
    if (res.valid_points < c.min_valid_points) {
      res.status = TrackStatus::kFallback;
      res.failure = "too few valid depth points to start the model (" + std::to_string(res.valid_points) + ")";
      ++m.fallbacks;
      commit(T0);
      return res;
    }
    res.status = TrackStatus::kInitialised;
    m.fuse(sample_points(frame, K, c.fusion_stride, c.normal_baseline_px, c.min_range_m, c.max_range_m, {}), T0);
    m.set_manhattan_reference(structure, T0, finest_mask, frame, K);
    commit(T0);
    return res;
  }

  // Prediction.
  Eigen::Isometry3d pred = *m.last_T;
  if (odom && m.last_odom) {
    pred = *m.last_T * (m.last_odom->inverse() * *odom);
  } else if (m.prev_T) {
    const Eigen::Isometry3d d = m.prev_T->inverse() * *m.last_T;
    const double dt_prev = m.last_t - m.prev_t, dt = frame.timestamp_s - m.last_t;
    const double s = dt_prev > 1e-6 && dt > 0 ? std::clamp(dt / dt_prev, 0.0, 3.0) : 1.0;
    Eigen::Isometry3d ds = Eigen::Isometry3d::Identity();
    ds.linear() = so3_exp(s * so3_log(d.linear()));
    ds.translation() = s * d.translation();
    pred = *m.last_T * ds;
  }
  res.T_predicted = pred;
  res.T_world_camera = pred;

  if (res.valid_points < c.min_valid_points) {
    res.status = TrackStatus::kFallback;
    res.failure = "too few valid depth points (" + std::to_string(res.valid_points) + " < " + std::to_string(c.min_valid_points) + ")";
    ++m.fallbacks;
    commit(pred);
    return res;
  }

  // Structural yaw of the prediction against the reference.
  const bool manhattan = c.manhattan_sigma_rad > 0 && odom && m.last_odom && m.manhattan_ref;
  double manhattan_sigma = c.manhattan_sigma_rad;  // this frame's: fixed, or from the Kalman gain
  double yaw_err = 0.0;  // the Kalman estimate of the prediction's yaw error (for the walls' offsets)
  if (manhattan) {
    if (c.manhattan_walls_only) update_extent(frame, K, pred, *m.manhattan_ref, c.min_range_m, &m.seen);
    const StructuralYaw y =
        structural_yaw(structure, pred, finest_mask, *m.manhattan_ref, c, c.manhattan_walls_only ? &m.seen : nullptr);
    if (c.manhattan_process_sigma_rad > 0) m.yaw_var += c.manhattan_process_sigma_rad * c.manhattan_process_sigma_rad;
    if (y.points >= c.manhattan_min_normals && std::abs(y.offset_rad) <= c.manhattan_gate_rad) {
      res.manhattan_offset_rad = y.offset_rad;
      res.manhattan_normals = y.points;
      if (c.manhattan_process_sigma_rad > 0) {
        // Gain P / (P + R) against the prediction's prior (sigma prior_sigma_rad): the measurement's
        // sigma in the solve is prior_sigma_rad * sqrt(R / P).
        const double R = c.manhattan_floor_sigma_rad * c.manhattan_floor_sigma_rad +
                         c.manhattan_info_inflation / std::max(y.information, 1e-12);
        manhattan_sigma = std::clamp(c.prior_sigma_rad * std::sqrt(R / std::max(m.yaw_var, 1e-12)), 1e-4, 10.0);
        yaw_err = y.offset_rad * m.yaw_var / (m.yaw_var + R);
        m.yaw_var = m.yaw_var * R / (m.yaw_var + R);
      }
    }
  }
  // Structural position of the prediction: per axis the walls' offsets against the stored ones.
  struct AxisTerm {
    Eigen::Vector3d u;   // world direction of the axis
    double shift = 0;    // the walls' correction of the prediction along u (m)
    double gain = 0;     // its total gain: an error the ICP adds along u is taken back by this share
  };
  std::vector<AxisTerm> wall_terms;
  if (manhattan && c.manhattan_walls_only && c.manhattan_process_sigma_rad > 0 && c.wall_position) {
    const std::vector<SourcePoint> far = sample_points(frame, K, finest, c.normal_baseline_px, c.min_range_m,
                                                       c.wall_position_range_m + 0.5, c.level_stride);
    const StructuralYaw lines = structural_yaw(far, pred, finest_mask, *m.manhattan_ref, c, &m.seen);
    std::array<double, 2> keep{1.0, 1.0};
    std::array<int, 2> count{0, 0};
    const Eigen::Vector3d t_ref = so3_exp({0, 0, -*m.manhattan_ref}) * pred.translation();
    const double q2 = c.wall_position_process_floor_m * c.wall_position_process_floor_m;
    for (int a = 0; a < 2; ++a) {
      m.wall_filter[a].x(0) = t_ref(a);
      m.wall_filter[a].P(0, 0) += q2;
    }
    for (const WallLine& w : lines.walls) {
      const std::optional<WallOffset> o =
          wall_offset(far, pred, finest_mask, *m.manhattan_ref, c, w, c.wall_position_range_m, yaw_err, m.yaw_var);
      if (!o) continue;
      const int a = w.axis, k = w.side > 0 ? 1 : 2;
      Impl::WallFilter& F = m.wall_filter[a];
      const double R = c.wall_position_floor_sigma_m * c.wall_position_floor_sigma_m + c.manhattan_info_inflation * o->var;
      const double z = o->offset - t_ref(a);  // the wall's offset from the camera
      const double nu = F.has[k] ? z - (F.x(k) - F.x(0)) : 0.0;
      if (!F.has[k] || (std::abs(nu) > c.wall_position_gate_m && nu * w.side < 0)) {
        // First seen, or a measurement beyond the stored wall (that was a face the space seen had
        // not yet passed): the wall at the camera's estimate plus the offset, correlated with it.
        F.x(k) = F.x(0) + z;
        F.P.row(k) = F.P.row(0);
        F.P.col(k) = F.P.col(0);
        F.P(k, k) = F.P(0, 0) + R;
        F.has[k] = true;
        continue;
      }
      if (std::abs(nu) > c.wall_position_gate_m) continue;
      Eigen::RowVector3d H = Eigen::RowVector3d::Zero();
      H(0) = -1.0;
      H(k) = 1.0;
      const double S = (H * F.P * H.transpose())(0, 0) + R;
      const Eigen::Vector3d K = F.P * H.transpose() / S;
      F.x += K * nu;
      F.P = (Eigen::Matrix3d::Identity() - K * H) * F.P;
      F.P = 0.5 * (F.P + F.P.transpose()).eval();
      keep[a] *= 1.0 + K(0);
      ++count[a];
    }
    const Eigen::Matrix3d Rw = so3_exp({0, 0, *m.manhattan_ref});
    for (int a = 0; a < 2; ++a) {
      if (count[a] == 0) continue;
      wall_terms.push_back({Rw.col(a), m.wall_filter[a].x(0) - t_ref(a), 1.0 - keep[a]});
      res.wall_position_walls += count[a];
    }
  }
  const Impl::Reference ref = m.render(K, pred);
  const GreyImage grey = c.photometric_weight > 0 ? grey_image(frame, c.photometric_blur_px) : GreyImage();
  std::vector<Eigen::Isometry3d> starts = {pred};
  if (!(odom && m.last_odom) && m.prev_T) starts.push_back(*m.last_T);  // constant velocity may be wrong: also try "no motion"
  std::string failure;
  bool low_overlap_only = false;  // the first attempt failed only the inlier test
  for (const Eigen::Isometry3d& start : starts) {
    const Impl::IcpOutcome o = m.icp(src, ref, pred, start, grey, K, frame.depth, odom && m.last_odom ? &pred : nullptr,
                                     res.manhattan_normals > 0 ? &res.manhattan_offset_rad : nullptr, manhattan_sigma);
    res.iterations += o.iterations;
    const double frac = static_cast<double>(o.inliers) / std::max(1, res.valid_points);
    const double jump_m = (o.T.translation() - pred.translation()).norm();
    const double jump_deg = rotation_deg(o.T, pred);
    std::string f;
    const double violation = odom && m.last_odom ? 0.0 : m.free_space_violation(src, ref, pred, o.T, finest_mask);
    if (frac < c.min_inlier_fraction) {
      f = "only " + std::to_string(static_cast<int>(100 * frac)) + "% of the points match the model (diverged or no overlap)";
    } else if (violation > c.max_free_space_violation) {
      f = std::to_string(static_cast<int>(100 * violation)) +
          "% of the points lie in front of the model's surfaces (the frame contradicts the map)";
    } else if (jump_m > c.max_jump_m || jump_deg > c.max_jump_deg) {
      f = "jump from the prediction too large (" + std::to_string(jump_m) + " m, " + std::to_string(jump_deg) + " deg)";
    } else if (o.min_eig < c.min_hessian_eigen && !(odom && m.last_odom)) {
      f = "degenerate geometry (smallest eigenvalue " + std::to_string(o.min_eig) + ")";
    }
    if (f.empty()) {
      res.status = TrackStatus::kTracked;
      res.T_world_camera = o.T;
      res.inliers = o.inliers;
      res.inlier_fraction = frac;
      res.rmse_m = o.rmse;
      res.min_eigenvalue = o.min_eig;
      const double sigma = 0.01;
      res.information = o.H / (sigma * sigma);
      res.failure.clear();
      break;
    }
    if (failure.empty()) {
      low_overlap_only = frac < c.min_inlier_fraction;
      failure = f;
      res.inliers = o.inliers;
      res.inlier_fraction = frac;
    }
  }
  if (res.status != TrackStatus::kTracked) {
    if (low_overlap_only && odom && m.last_odom &&
        m.free_space_violation(src, ref, pred, pred, finest_mask) <= c.max_free_space_violation) {
      res.status = TrackStatus::kOdometryOnly;  // new ground: fused and mapped at the odometry's pose
      res.T_world_camera = pred;
      ++m.odometry_only;
    } else {
      res.status = TrackStatus::kFallback;
      res.failure = failure;
      res.T_world_camera = pred;
      ++m.fallbacks;
      commit(pred);
      return res;
    }
  }
  if (res.status == TrackStatus::kTracked && res.manhattan_normals > 0) ++m.manhattan_frames;
  if (!wall_terms.empty()) {
    // The walls' correction after the ICP: the error measured at the prediction moved with the
    // estimate's translation since.
    Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    for (const AxisTerm& w : wall_terms)
      shift += (w.shift - w.gain * w.u.dot(res.T_world_camera.translation() - pred.translation())) * w.u;
    res.T_world_camera.translation() += shift;
    res.wall_position_correction_m = shift.head<2>();
    ++m.wall_position_frames;
  }
  m.fuse(sample_points(frame, K, c.fusion_stride, c.normal_baseline_px, c.min_range_m, c.max_range_m, {}), res.T_world_camera);
  if (!m.manhattan_ref) m.set_manhattan_reference(structure, res.T_world_camera, finest_mask, frame, K);
  commit(res.T_world_camera);
  return res;
}

}  // namespace opo

