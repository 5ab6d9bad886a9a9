#include "opo/mapping/object_landmarks.h"

#include <ceres/ceres.h>

#include <algorithm>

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

LandmarkWindow::LandmarkWindow(const LandmarkWindowConfig& config) : cfg_(config) {}

void LandmarkWindow::reset() { frames_.clear(); }

Eigen::Isometry3d LandmarkWindow::add_and_optimise(const Eigen::Isometry3d& T_tracked, const std::vector<ObservedBox>& boxes,
                                                   const std::map<int, Ellipsoid>& objects, const PinholeCamera& K,
                                                   int* used_boxes) {
  Frame f;
  f.T_tracked = T_tracked;
  // The new frame starts at its tracked motion from the previous frame's current estimate.
  f.T = frames_.empty() ? T_tracked : frames_.back().T * (frames_.back().T_tracked.inverse() * T_tracked);
  for (const ObservedBox& ob : boxes) {
    const ImageBox& b = ob.box;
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

  int n_boxes = 0;
  for (const Frame& fr : frames_) n_boxes += static_cast<int>(fr.boxes.size());
  if (used_boxes) *used_boxes = 0;
  if (n_boxes == 0) return frames_.back().T;

  std::vector<std::array<double, 6>> x(frames_.size());
  for (auto& v : x) v.fill(0.0);
  ceres::Problem problem;
  for (std::size_t i = 0; i < frames_.size(); ++i) problem.AddParameterBlock(x[i].data(), 6);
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
        new MotionCost{frames_[i].T, frames_[i + 1].T, frames_[i].T_tracked.inverse() * frames_[i + 1].T_tracked,
                       cfg_.motion_sigma_rad, cfg_.motion_sigma_m});
    problem.AddResidualBlock(c, nullptr, x[i].data(), x[i + 1].data());
  }
  int used = 0;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    for (const auto& [id, b] : frames_[i].boxes) {
      const Ellipsoid& e = objects.at(id);
      if (!project_ellipsoid(e, K, frames_[i].T).ok()) continue;
      auto* c = new ceres::NumericDiffCostFunction<BoxCost, ceres::CENTRAL, 2, 6>(
          new BoxCost{frames_[i].T, e, K, b.as_vector(), cfg_.box_sigma_px});
      problem.AddResidualBlock(c, new ceres::HuberLoss(cfg_.huber_px / cfg_.box_sigma_px), x[i].data());
      ++used;
    }
  }
  if (used_boxes) *used_boxes = used;
  if (used == 0) return frames_.back().T;
  ceres::Solver::Options opt;
  opt.max_num_iterations = cfg_.max_iterations;
  opt.linear_solver_type = ceres::DENSE_QR;
  opt.num_threads = 1;
  opt.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE) return frames_.back().T;
  for (std::size_t i = 0; i < frames_.size(); ++i) frames_[i].T = apply(frames_[i].T, x[i].data());
  return frames_.back().T;
}

}  // namespace opo
