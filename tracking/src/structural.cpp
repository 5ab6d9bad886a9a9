#include "structural.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "opo/core/geometry.h"
#include "opo/perception/normal_yaw.h"

namespace opo::tracking {
namespace {

constexpr double kWallMargin = 0.3;     // m: a wall's points reach at most this beyond the extent
constexpr double kExtentRange = 7.0;    // m: points further than this are too noisy for the extent
constexpr double kExtentQuantile = 0.005;
// Points along a horizontal line, accumulated for a total least-squares fit. A depth error dz
// moves a point along its ray by dz * (ra, rc) (the point over its depth), so the scatter holds
// the noise's covariance sigma^2 r r^T: seen obliquely (r with a component along the line) its
// cross term turns the principal direction by about sigma^2 sin 2phi / (2 x the variance along),
// which matters for a short piece of wall far away. The direction is taken from the scatter less
// that covariance (errors in variables with the noise model's covariance).
struct LineFit {
  double n = 0, sa = 0, sc = 0, saa = 0, scc = 0, sac = 0, s2 = 0, sn = 0;
  double naa = 0, ncc = 0, nac = 0;  // the noise's covariance, summed
  void add(double along, double across, double sigma, double normal, double ra, double rc) {
    n += 1;
    sa += along;
    sc += across;
    saa += along * along;
    scc += across * across;
    sac += along * across;
    s2 += sigma * sigma;
    sn += normal;
    naa += sigma * sigma * ra * ra;
    ncc += sigma * sigma * rc * rc;
    nac += sigma * sigma * ra * rc;
  }
  // Total least squares: centroid, the principal direction's angle against the "along" axis
  // (the noise's covariance removed), the variance along and the variance across the line (the
  // points' scatter, noise included).
  void fit(double* ma, double* mc, double* theta, double* along2, double* perp2) const {
    *ma = sa / n;
    *mc = sc / n;
    const double caa = saa / n - *ma * *ma, ccc = scc / n - *mc * *mc, cac = sac / n - *ma * *mc;
    // The noise's level from the scatter across the line (a plane's is the noise alone), so a
    // noise model off by a factor removes the right share: the across variance over the
    // model's across the line of the plain fit.
    const double t0 = 0.5 * std::atan2(2.0 * cac, caa - ccc), s0 = std::sin(t0), c0 = std::cos(t0);
    const double across_scatter = s0 * s0 * caa + c0 * c0 * ccc - 2.0 * s0 * c0 * cac;
    const double across_model = (s0 * s0 * naa + c0 * c0 * ncc - 2.0 * s0 * c0 * nac) / n;
    const double k = across_model > 0 ? across_scatter / across_model / n : 0.0;
    *theta = 0.5 * std::atan2(2.0 * (cac - k * nac), (caa - k * naa) - (ccc - k * ncc));
    const double root = std::sqrt(0.25 * (caa - ccc) * (caa - ccc) + cac * cac);
    *along2 = 0.5 * (caa + ccc) + root;
    *perp2 = std::max(0.0, 0.5 * (caa + ccc) - root);
  }
};

}  // namespace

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
namespace {

constexpr double kNormalGate = 0.26;  // 15 deg: the normals' noise
constexpr double kPlaneBin = 0.15;    // m
constexpr int kMinLineFit = 40;
constexpr double kMinSpread = 0.2;    // m, standard deviation along the line
constexpr double kOutlier = 0.0087;   // 0.5 deg
constexpr double kMaxScatter = 1.5;   // x the depth noise model's sigma
constexpr double kMergeGap = 0.08;    // m: lines of two bins closer than this are one plane
constexpr double kWindow = 3.0;       // x a point's depth noise sigma: its distance to its line

// A point of a vertical surface near one of the axes, in the reference's axes.
struct AxisPoint {
  float along, across, sigma, normal;
  float ra, rc;  // the point's shift along and across per metre of depth
  int axis;
};
struct Line {
  int axis;
  double ma, mc, slope, n;
};

// Pass 1: the points near the axes, and per axis and offset bin of kPlaneBin their line fit.
std::vector<AxisPoint> axis_points(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& T, int mask, double ref,
                                   const TrackerConfig& cfg, std::unordered_map<std::int64_t, LineFit>* bins) {
  const Eigen::Matrix3d Rz = so3_exp({0, 0, -ref});  // world -> reference axes
  const Eigen::Matrix3f A = (Rz * T.linear()).cast<float>();
  const Eigen::Vector3f t = (Rz * T.translation()).cast<float>();
  const float max_z = static_cast<float>(std::sin(cfg.manhattan_max_tilt_rad));
  const float axis_cos = static_cast<float>(std::cos(kNormalGate));
  std::vector<AxisPoint> pts;
  for (const SourcePoint& s : src) {
    if (!(s.level_mask & mask)) continue;
    const Eigen::Vector3f n = A * s.n;
    if (std::abs(n.z()) > max_z) continue;
    const int axis = std::abs(n.x()) >= axis_cos ? 0 : std::abs(n.y()) >= axis_cos ? 1 : -1;
    if (axis < 0) continue;
    const Eigen::Vector3f p = A * s.p + t;
    const Eigen::Vector3f r = A * s.p / s.p.z();  // the point per metre of depth
    const float sigma = static_cast<float>(cfg.noise_floor_m + cfg.noise_coeff_per_m * s.p.z() * s.p.z());
    pts.push_back({p(1 - axis), p(axis), sigma, n(axis), r(1 - axis), r(axis), axis});
    const std::int64_t bin = static_cast<std::int64_t>(std::floor(p(axis) / kPlaneBin));
    (*bins)[bin * 2 + axis].add(p(1 - axis), p(axis), sigma, n(axis), r(1 - axis), r(axis));
  }
  return pts;
}

// The bins' lines, largest first; one plane whose points straddle a bin boundary is two bins:
// merged into the larger one's line (the cut would truncate the noise of its far end and turn
// the line towards the axis).
std::vector<Line> merged_planes(const std::unordered_map<std::int64_t, LineFit>& bins) {
  std::vector<Line> lines;
  for (const auto& [key, g] : bins) {
    if (g.n < kMinLineFit) continue;
    double ma, mc, theta, along2, perp2;
    g.fit(&ma, &mc, &theta, &along2, &perp2);
    lines.push_back({static_cast<int>(key & 1), ma, mc, std::tan(theta), g.n});
  }
  std::sort(lines.begin(), lines.end(), [](const Line& a, const Line& b) { return a.n > b.n; });
  std::vector<Line> planes;
  for (const Line& l : lines) {
    bool merged = false;
    for (const Line& q : planes)
      merged = merged || (q.axis == l.axis && std::abs(q.mc + q.slope * (l.ma - q.ma) - l.mc) < kMergeGap);
    if (!merged) planes.push_back(l);
  }
  return planes;
}

// Pass 2: each plane's points are those within kWindow sigma of its line, whatever their bin.
std::vector<LineFit> plane_groups(const std::vector<AxisPoint>& pts, const std::vector<Line>& planes) {
  std::vector<LineFit> groups(planes.size());
  for (const AxisPoint& q : pts) {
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
    if (best >= 0) groups[best].add(q.along, q.across, q.sigma, q.normal, q.ra, q.rc);
  }
  return groups;
}

// The planes' rotations (offset, weight, points) combined: weighted by the slope's information,
// those more than kOutlier from the weighted median left out.
void combine(std::vector<std::array<double, 3>> est, StructuralYaw* out) {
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
    out->points += static_cast<int>(e[2]);
    out->information += e[1];
  }
  out->offset_rad = num / den;
}

}  // namespace

StructuralYaw structural_yaw(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& T, int mask, double ref,
                             const TrackerConfig& cfg, const SeenExtent* walls) {
  std::unordered_map<std::int64_t, LineFit> bins;
  const std::vector<AxisPoint> pts = axis_points(src, T, mask, ref, cfg, &bins);
  const std::vector<Line> planes = merged_planes(bins);
  const std::vector<LineFit> groups = plane_groups(pts, planes);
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
  if (!est.empty()) combine(std::move(est), &out);
  return out;
}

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


void StructuralReference::set_axes(const std::vector<SourcePoint>& src, const Eigen::Isometry3d& T, int mask,
                                   const RgbdFrame& frame, const PinholeCamera& K) {
  if (cfg_.manhattan_sigma_rad <= 0 || axes_) return;
  std::vector<Eigen::Vector3f> n;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  for (const SourcePoint& s : src)
    if (s.level_mask & mask) n.push_back(R * s.n);
  const NormalYaw peak = dominant_normal_yaw(n, cfg_.manhattan_max_tilt_rad, 0.035, 0.0);
  if (peak.normals == 0) return;
  double ref = peak.yaw_rad;
  StructuralYaw y;
  for (int it = 0; it < 3; ++it) {  // re-centre the axes' gates on the lines found
    SeenExtent e;
    if (cfg_.manhattan_walls_only) update_extent(frame, K, T, ref, cfg_.min_range_m, &e);
    y = structural_yaw(src, T, mask, ref, cfg_, cfg_.manhattan_walls_only ? &e : nullptr);
    if (y.points < cfg_.manhattan_min_normals) return;
    ref += y.offset_rad;
  }
  axes_ = ref;
  if (cfg_.manhattan_walls_only) update_extent(frame, K, T, ref, cfg_.min_range_m, &seen_);
}

StructuralReference::YawMeasurement StructuralReference::measure_yaw(const std::vector<SourcePoint>& src,
                                                                     const Eigen::Isometry3d& pred, int mask,
                                                                     const RgbdFrame& frame, const PinholeCamera& K,
                                                                     TrackResult* res) {
  const TrackerConfig& c = cfg_;
  YawMeasurement out;
  out.sigma_rad = c.manhattan_sigma_rad;
  if (c.manhattan_walls_only) update_extent(frame, K, pred, *axes_, c.min_range_m, &seen_);
  const StructuralYaw y = structural_yaw(src, pred, mask, *axes_, c, c.manhattan_walls_only ? &seen_ : nullptr);
  if (c.manhattan_process_sigma_rad > 0) yaw_var_ += c.manhattan_process_sigma_rad * c.manhattan_process_sigma_rad;
  if (y.points < c.manhattan_min_normals || std::abs(y.offset_rad) > c.manhattan_gate_rad) return out;
  res->manhattan_offset_rad = y.offset_rad;
  res->manhattan_normals = y.points;
  if (c.manhattan_process_sigma_rad > 0) {
    // Gain P / (P + R) against the prediction's prior (sigma prior_sigma_rad): the measurement's
    // sigma in the solve is prior_sigma_rad * sqrt(R / P).
    const double R = c.manhattan_floor_sigma_rad * c.manhattan_floor_sigma_rad +
                     c.manhattan_info_inflation / std::max(y.information, 1e-12);
    out.sigma_rad = std::clamp(c.prior_sigma_rad * std::sqrt(R / std::max(yaw_var_, 1e-12)), 1e-4, 10.0);
    out.yaw_err_rad = y.offset_rad * yaw_var_ / (yaw_var_ + R);
    yaw_var_ = yaw_var_ * R / (yaw_var_ + R);
  }
  return out;
}

bool StructuralReference::update_wall(const WallLine& w, const WallOffset& o, double t_ref, double* keep) {
  const TrackerConfig& c = cfg_;
  const int k = w.side > 0 ? 1 : 2;
  WallFilter& F = wall_filter_[w.axis];
  const double R = c.wall_position_floor_sigma_m * c.wall_position_floor_sigma_m + c.manhattan_info_inflation * o.var;
  const double z = o.offset - t_ref;  // the wall's offset from the camera
  const double nu = F.has[k] ? z - (F.x(k) - F.x(0)) : 0.0;
  if (!F.has[k] || (std::abs(nu) > c.wall_position_gate_m && nu * w.side < 0)) {
    // First seen, or a measurement beyond the stored wall (that was a face the space seen had
    // not yet passed): the wall at the camera's estimate plus the offset, correlated with it.
    F.x(k) = F.x(0) + z;
    F.P.row(k) = F.P.row(0);
    F.P.col(k) = F.P.col(0);
    F.P(k, k) = F.P(0, 0) + R;
    F.has[k] = true;
    return false;
  }
  if (std::abs(nu) > c.wall_position_gate_m) return false;
  Eigen::RowVector3d H = Eigen::RowVector3d::Zero();
  H(0) = -1.0;
  H(k) = 1.0;
  const double S = (H * F.P * H.transpose())(0, 0) + R;
  const Eigen::Vector3d K = F.P * H.transpose() / S;
  F.x += K * nu;
  F.P = (Eigen::Matrix3d::Identity() - K * H) * F.P;
  F.P = 0.5 * (F.P + F.P.transpose()).eval();
  *keep *= 1.0 + K(0);
  return true;
}

std::vector<AxisTerm> StructuralReference::measure_walls(const RgbdFrame& frame, const PinholeCamera& K,
                                                         const Eigen::Isometry3d& pred, int mask, double yaw_err,
                                                         TrackResult* res) {
  const TrackerConfig& c = cfg_;
  const std::vector<SourcePoint> far =
      sample_points(frame, K, c.pixel_stride, c.normal_baseline_px, c.min_range_m, c.wall_position_range_m + 0.5, c.level_stride);
  const StructuralYaw lines = structural_yaw(far, pred, mask, *axes_, c, &seen_);
  std::array<double, 2> keep{1.0, 1.0};
  std::array<int, 2> count{0, 0};
  const Eigen::Vector3d t_ref = so3_exp({0, 0, -*axes_}) * pred.translation();
  const double q2 = c.wall_position_process_floor_m * c.wall_position_process_floor_m;
  for (int a = 0; a < 2; ++a) {
    wall_filter_[a].x(0) = t_ref(a);
    wall_filter_[a].P(0, 0) += q2;
  }
  for (const WallLine& w : lines.walls) {
    const std::optional<WallOffset> o =
        wall_offset(far, pred, mask, *axes_, c, w, c.wall_position_range_m, yaw_err, yaw_var_);
    if (o && update_wall(w, *o, t_ref(w.axis), &keep[w.axis])) ++count[w.axis];
  }
  std::vector<AxisTerm> terms;
  const Eigen::Matrix3d Rw = so3_exp({0, 0, *axes_});
  for (int a = 0; a < 2; ++a) {
    if (count[a] == 0) continue;
    terms.push_back({Rw.col(a), wall_filter_[a].x(0) - t_ref(a), 1.0 - keep[a]});
    res->wall_position_walls += count[a];
  }
  return terms;
}

Eigen::Vector3d wall_correction(const std::vector<AxisTerm>& terms, const Eigen::Isometry3d& T_est,
                                const Eigen::Isometry3d& pred) {
  // The error measured at the prediction, moved with the estimate's translation since.
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (const AxisTerm& w : terms) shift += (w.shift - w.gain * w.u.dot(T_est.translation() - pred.translation())) * w.u;
  return shift;
}

}  // namespace opo::tracking
