#include "opo/mapping/object_landmarks.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

#include "opo/core/geometry.h"

namespace opo {
namespace {

// Pose = [so3_exp(w) R0 | t0 + v] for the 6 parameters (w, v).
Eigen::Isometry3d apply(const Eigen::Isometry3d& T0, const double* x) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(x[0], x[1], x[2])) * T0.linear();
  T.translation() = T0.translation() + Eigen::Vector3d(x[3], x[4], x[5]);
  return T;
}

struct MotionCost {
  Eigen::Isometry3d T0a, T0b, measured;  // linearisation points, measured relative motion
  double sr, st;
  bool operator()(const double* a, const double* b, double* r) const {
    const Eigen::Isometry3d E = measured.inverse() * (apply(T0a, a).inverse() * apply(T0b, b));
    const Eigen::Vector3d w = so3_log(E.linear());
    for (int k = 0; k < 3; ++k) {
      r[k] = w[k] / sr;
      r[3 + k] = E.translation()[k] / st;
    }
    return true;
  }
};

struct BoxCost {
  Eigen::Isometry3d T0;
  Ellipsoid ellipsoid;
  PinholeCamera K;
  Eigen::Vector4d observed;
  double sigma;
  bool operator()(const double* x, double* r) const {
    const ProjectedBox p = project_ellipsoid(ellipsoid, K, apply(T0, x));
    if (!p.ok()) return false;
    // Box centres only: an inscribed ellipsoid's outline is smaller than the object's, so box
    // sides would pull the camera towards the object; the centres carry the lateral position.
    const Eigen::Vector2d e = (p.box.center() - Eigen::Vector2d(0.5 * (observed[0] + observed[2]), 0.5 * (observed[1] + observed[3]))) / sigma;
    r[0] = e[0];
    r[1] = e[1];
    return true;
  }
};

double iou(const ImageBox& a, const ImageBox& b) {
  const double w = std::min(a.x_max, b.x_max) - std::max(a.x_min, b.x_min);
  const double h = std::min(a.y_max, b.y_max) - std::max(a.y_min, b.y_min);
  if (w <= 0 || h <= 0) return 0.0;
  const double i = w * h;
  return i / (a.width() * a.height() + b.width() * b.height() - i);
}

}  // namespace

std::vector<ObservedBox> unoccluded_mask_boxes(const RgbdFrame& f, double gap, std::vector<int>* instance_ids) {
  std::vector<ObservedBox> out;
  if (instance_ids) instance_ids->clear();
  const int W = f.depth.width, H = f.depth.height;
  if (f.instance_mask.size() != static_cast<std::size_t>(W) * H || W == 0) return out;
  struct Acc {
    int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
    bool occluded = false;
  };
  std::map<int, Acc> acc;
  auto depth = [&](std::size_t i) {
    const float d = f.depth.depth_m[i];
    return std::isfinite(d) && d > 0 ? d : 0.0f;
  };
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const int id = f.instance_mask[i];
      if (id == 0) continue;
      Acc& a = acc[id];
      a.x0 = std::min(a.x0, u);
      a.y0 = std::min(a.y0, v);
      a.x1 = std::max(a.x1, u);
      a.y1 = std::max(a.y1, v);
      if (a.occluded) continue;
      const float d = depth(i);
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4 && !a.occluded; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
        const std::size_t j = static_cast<std::size_t>(vv) * W + uu;
        const int other = f.instance_mask[j];
        if (other == 0 || other == id) continue;
        const float dj = depth(j);
        // Unknown depth on either side: the occluder cannot be ruled out.
        if (d == 0 || dj == 0 || dj < d - gap) a.occluded = true;
      }
    }
  for (const auto& [id, a] : acc) {
    if (a.occluded) continue;
    if (std::find(f.truncated_ids.begin(), f.truncated_ids.end(), id) != f.truncated_ids.end()) continue;
    out.push_back({ImageBox{double(a.x0), double(a.y0), double(a.x1 + 1), double(a.y1 + 1)}, -1});
    if (instance_ids) instance_ids->push_back(id);
  }
  return out;
}

LandmarkWindow::LandmarkWindow(const LandmarkWindowConfig& config) : cfg_(config) {}

void LandmarkWindow::reset() { frames_.clear(); }

Eigen::Isometry3d LandmarkWindow::add_and_optimise(const Eigen::Isometry3d& T_tracked, const std::vector<ObservedBox>& boxes,
                                                   const std::map<int, Ellipsoid>& objects, const PinholeCamera& K,
                                                   int* used_boxes) {
  Frame f;
  f.T_tracked = T_tracked;
  // The tracker's motion since the previous frame: from the pose this window returned for it
  // when the caller fed that back to the tracker, else from the previous tracked pose.
  if (!frames_.empty())
    f.motion = (cfg_.corrections_fed_back ? frames_.back().T_returned : frames_.back().T_tracked).inverse() * T_tracked;
  // The new frame starts at that motion from the previous frame's current estimate.
  f.T = frames_.empty() ? T_tracked : frames_.back().T * f.motion;
  // Rounding in the chain of products would otherwise grow: the caller's tracker composes the
  // returned pose with its own motion, and the inverse of a slightly non-orthonormal rotation
  // taken as its transpose amplifies the error every frame (measured: x3 per frame).
  f.T.linear() = orthonormalize(f.T.linear());
  for (const ObservedBox& ob : boxes) {
    const ImageBox& b = ob.box;
    if (b.width() * b.height() < cfg_.min_box_pixels) continue;
    if (b.width() > cfg_.max_box_fraction * K.width || b.height() > cfg_.max_box_fraction * K.height) continue;
    if (b.x_min < cfg_.border_px || b.y_min < cfg_.border_px || b.x_max > K.width - cfg_.border_px ||
        b.y_max > K.height - cfg_.border_px)
      continue;  // truncated: the box does not bound the object
    int id = ob.object_id;
    if (id < 0) {
      double best = cfg_.min_box_overlap;
      for (const auto& [oid, e] : objects) {
        const ProjectedBox p = project_ellipsoid(e, K, f.T);
        if (!p.ok()) continue;
        const double o = iou(p.box, b);
        if (o > best) {
          best = o;
          id = oid;
        }
      }
    }
    if (id >= 0 && objects.count(id)) f.boxes.emplace_back(id, b);
  }
  frames_.push_back(f);
  while (static_cast<int>(frames_.size()) > cfg_.window) frames_.pop_front();
  auto finish = [this]() {
    frames_.back().T.linear() = orthonormalize(frames_.back().T.linear());
    frames_.back().T_returned = frames_.back().T;
    return frames_.back().T;
  };

  int n_boxes = 0;
  for (const Frame& fr : frames_) n_boxes += static_cast<int>(fr.boxes.size());
  if (used_boxes) *used_boxes = 0;
  if (n_boxes == 0) return finish();

  std::vector<std::array<double, 6>> x(frames_.size());
  for (auto& v : x) v.fill(0.0);
  ceres::Problem problem;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    problem.AddParameterBlock(x[i].data(), 6);
    // Planar: the rotation about the world's x and y axes and the height stay fixed.
    if (cfg_.planar) problem.SetManifold(x[i].data(), new ceres::SubsetManifold(6, {0, 1, 5}));
  }
  {  // the oldest pose is the window's soft anchor (boxes may still move the whole window)
    struct Anchor {
      double sr, st;
      bool operator()(const double* a, double* r) const {
        for (int k = 0; k < 3; ++k) {
          r[k] = a[k] / sr;
          r[3 + k] = a[3 + k] / st;
        }
        return true;
      }
    };
    problem.AddResidualBlock(new ceres::NumericDiffCostFunction<Anchor, ceres::CENTRAL, 6, 6>(
                                 new Anchor{cfg_.anchor_sigma_rad, cfg_.anchor_sigma_m}),
                             nullptr, x[0].data());
  }
  for (std::size_t i = 0; i + 1 < frames_.size(); ++i) {
    auto* c = new ceres::NumericDiffCostFunction<MotionCost, ceres::CENTRAL, 6, 6, 6>(
        new MotionCost{frames_[i].T, frames_[i + 1].T, frames_[i + 1].motion,
                       cfg_.motion_sigma_rad, cfg_.motion_sigma_m});
    problem.AddResidualBlock(c, nullptr, x[i].data(), x[i + 1].data());
  }
  int used = 0;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    for (const auto& [id, b] : frames_[i].boxes) {
      const auto it = objects.find(id);  // an object of an older frame may be gone (merged, no longer good)
      if (it == objects.end()) continue;
      const Ellipsoid& e = it->second;
      if (!project_ellipsoid(e, K, frames_[i].T).ok()) continue;
      auto* c = new ceres::NumericDiffCostFunction<BoxCost, ceres::CENTRAL, 2, 6>(
          new BoxCost{frames_[i].T, e, K, b.as_vector(), cfg_.box_sigma_px});
      problem.AddResidualBlock(c, new ceres::HuberLoss(cfg_.huber_px / cfg_.box_sigma_px), x[i].data());
      ++used;
    }
  }
  if (used_boxes) *used_boxes = used;
  if (used == 0) return finish();
  ceres::Solver::Options opt;
  opt.max_num_iterations = cfg_.max_iterations;
  opt.linear_solver_type = ceres::DENSE_QR;
  opt.num_threads = 1;
  opt.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE) return finish();
  // A solve that moves any pose further than a few frames of drift is an outlier (a wrong
  // association, an object model that changed, a near-degenerate set of boxes): rejected.
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    const Eigen::Map<const Eigen::Vector3d> w(x[i].data()), v(x[i].data() + 3);
    if (!w.allFinite() || !v.allFinite() || w.norm() > cfg_.max_step_rad || v.norm() > cfg_.max_step_m) return finish();
  }
  for (std::size_t i = 0; i < frames_.size(); ++i) frames_[i].T = apply(frames_[i].T, x[i].data());
  return finish();
}

}  // namespace opo
