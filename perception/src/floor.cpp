// Floor plane: RANSAC with a "nothing below" score, least-squares refinement (floor.h).
#include "opo/perception/floor.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>

#include "opo/core/config_fields.h"

namespace opo {
namespace {

using namespace config;

template <class C, class V>
void visit_floor(C& c, V& v) {
  v("max_tilt_deg", c.max_tilt_deg, in(0.0, 80.0));
  v("inlier_distance_m", c.inlier_distance_m, in(0.001, 0.5));
  v("iterations", c.iterations, in(1, 100000));
  v("below_weight", c.below_weight, in(0.0, 1000.0));
  v("below_margin_m", c.below_margin_m, in(0.0, 5.0));
  v("min_inliers", c.min_inliers, in(3, 1e9));
  v("max_points", c.max_points, in(100, 1e8));
  v("seed", c.seed);
}

struct Count {
  int inliers = 0, below = 0;
};

Count count(const std::vector<Eigen::Vector3d>& pts, const Plane& p, const FloorConfig& c) {
  Count k;
  for (const auto& x : pts) {
    const double d = p.signed_distance(x);
    if (std::abs(d) <= c.inlier_distance_m) ++k.inliers;
    else if (d < -c.below_margin_m) ++k.below;
  }
  return k;
}

double score(const Count& k, const FloorConfig& c) { return k.inliers - c.below_weight * k.below; }

// Total least squares over the points within the inlier distance of `p`; false if too few.
bool refine(const std::vector<Eigen::Vector3d>& pts, const FloorConfig& c, Plane* p, Eigen::Vector3d* centroid) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& x : pts)
    if (std::abs(p->signed_distance(x)) <= c.inlier_distance_m) {
      mean += x;
      ++n;
    }
  if (n < 3) return false;
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& x : pts)
    if (std::abs(p->signed_distance(x)) <= c.inlier_distance_m) cov += (x - mean) * (x - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Vector3d nrm = es.eigenvectors().col(0);
  if (nrm.z() < 0) nrm = -nrm;
  p->normal = nrm;
  p->offset = -nrm.dot(mean);
  *centroid = mean;
  return true;
}

}  // namespace

OPO_CONFIG_IO(FloorConfig, visit_floor)

Result<FloorEstimate> estimate_floor(const std::vector<Eigen::Vector3d>& points, const FloorConfig& config) {
  if (Status s = config.validate(); !s) return s;
  std::vector<Eigen::Vector3d> pts;
  const std::size_t stride = std::max<std::size_t>(1, (points.size() + config.max_points - 1) / config.max_points);
  for (std::size_t i = 0; i < points.size(); i += stride)
    if (points[i].allFinite()) pts.push_back(points[i]);
  if (static_cast<int>(pts.size()) < config.min_inliers)
    return Status::infeasible("floor: " + std::to_string(pts.size()) + " points, fewer than min_inliers (" +
                              std::to_string(config.min_inliers) + ")");
  const double cos_max = std::cos(config.max_tilt_deg * M_PI / 180.0);
  std::mt19937_64 rng(config.seed);
  std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
  Plane best;
  double best_score = -1e300;
  bool found = false;
  for (int it = 0; it < config.iterations; ++it) {
    const Eigen::Vector3d& a = pts[pick(rng)];
    const Eigen::Vector3d& b = pts[pick(rng)];
    const Eigen::Vector3d& c = pts[pick(rng)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!(len > 1e-9)) continue;
    n /= len;
    if (n.z() < 0) n = -n;
    if (n.z() < cos_max) continue;
    Plane p;
    p.normal = n;
    p.offset = -n.dot(a);
    const Count k = count(pts, p, config);
    if (k.inliers < config.min_inliers) continue;
    const double s = score(k, config);
    if (!found || s > best_score) {
      best = p;
      best_score = s;
      found = true;
    }
  }
  if (!found)
    return Status::infeasible("floor: no plane within " + std::to_string(static_cast<int>(config.max_tilt_deg)) +
                              " deg of +z has " + std::to_string(config.min_inliers) + " points within " +
                              std::to_string(config.inlier_distance_m) + " m");
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int round = 0; round < 3; ++round) {
    Plane p = best;
    if (!refine(pts, config, &p, &centroid)) break;
    best = p;
  }
  FloorEstimate f;
  f.plane = best;
  const Count k = count(pts, best, config);
  f.inliers = k.inliers;
  f.points_below = k.below;
  f.tilt_deg = std::acos(std::clamp(best.normal.z(), -1.0, 1.0)) * 180.0 / M_PI;
  // z on the plane above/below the centroid's (x, y).
  f.height_m = -(best.offset + best.normal.x() * centroid.x() + best.normal.y() * centroid.y()) / best.normal.z();
  return f;
}

Eigen::Isometry3d levelling_transform(const FloorEstimate& floor, bool rotate) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (!rotate) {
    T.translation().z() = -floor.height_m;
    return T;
  }
  // R n = +z; the plane n·x + d = 0 becomes z + d = 0, shifted by d to z = 0.
  T.linear() = Eigen::Quaterniond::FromTwoVectors(floor.plane.normal, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation().z() = floor.plane.offset;
  return T;
}

}  // namespace opo
