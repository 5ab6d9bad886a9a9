#include "icp.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "opo/core/geometry.h"

namespace opo::tracking {
namespace {

struct NormalEquations {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  int n_in = 0;
  double sse = 0, wsum = 0;
};

struct SolveSystem {
  Eigen::Matrix<double, 6, 6> H;
  Eigen::Matrix<double, 6, 1> g;
  bool planar = false;
};

// Left update rotating about the point c (the camera centre: well conditioned, and the
// Hessian's eigenvalues then mean the same in any world frame): x -> R(w) (x - c) + c + v.
Eigen::Isometry3d exp_update(const Eigen::Matrix<double, 6, 1>& d, const Eigen::Isometry3d& T, const Eigen::Vector3d& c) {
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  D.linear() = so3_exp(d.head<3>());
  D.translation() = c - D.linear() * c + d.tail<3>();
  Eigen::Isometry3d out = D * T;
  out.linear() = orthonormalize(out.linear());
  return out;
}

// The point-to-plane terms of one ICP iteration at level lv: every source point of the level
// matched to the nearest rendered surfel within `gate` and a (2R+1)^2 window, Tukey-weighted and
// weighted by the inverse variance of the depth noise at the model point's depth.
NormalEquations geometric_terms(const TrackerConfig& cfg, const std::vector<SourcePoint>& src, const Reference& ref,
                                const Eigen::Isometry3d& Tref_inv, const Eigen::Isometry3d& T, int lv, double gate,
                                int R) {
  NormalEquations ne;
  auto& H = ne.H;
  auto& g = ne.g;
  int& n_in = ne.n_in;
  double& sse = ne.sse;
  double& wsum = ne.wsum;
  const Eigen::Matrix3f Rw = T.linear().cast<float>();
  const Eigen::Vector3f tw = T.translation().cast<float>();
  const Eigen::Isometry3f Tc = (Tref_inv * T).cast<float>();  // source camera -> reference camera
  const Eigen::Vector3d c0 = T.translation();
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
  return ne;
}

// The photometric terms: the frame's blurred grey values at the projections of the visible
// model surfels against the surfels' own, the brightness offset re-estimated (*offset).
void add_photometric_terms(const TrackerConfig& cfg, const Reference& ref, const std::vector<int>& photo,
                           const Eigen::Isometry3d& T, const GreyImage& grey, const PinholeCamera& K,
                           const DepthImage& frame_depth, double w_photo, float* offset_io, NormalEquations* ne) {
  auto& H = ne->H;
  auto& g = ne->g;
  float& offset = *offset_io;
  const Eigen::Vector3d c0 = T.translation();
  const Eigen::Isometry3d Tinv = T.inverse();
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

// The system solved for the update: with an odometry prior, the prior (and the structural
// yaw) added, the points' information capped, and directions the geometry barely constrains
// held at the prior's value; with planar correction only yaw and x, y free.
SolveSystem constrained_system(const TrackerConfig& cfg, const NormalEquations& ne, const Eigen::Isometry3d& T,
                               const Eigen::Isometry3d& T_ref, const Eigen::Isometry3d* prior, double s_geo,
                               const double* manhattan_offset_at_ref, double manhattan_sigma_rad) {
  const auto& H = ne.H;
  const auto& g = ne.g;
  const int n_in = ne.n_in;
  const double wsum = ne.wsum;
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
    dp.head<3>() = so3_log(prior->linear() * T.linear().transpose());
    dp.tail<3>() = prior->translation() - T.translation();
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
      const Eigen::Matrix3d M = T.linear() * T_ref.linear().transpose();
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
  return {H_solve, g_solve, planar};
}

}  // namespace



IcpOutcome icp(const TrackerConfig& cfg, const std::vector<SourcePoint>& src, const Reference& ref, const Eigen::Isometry3d& T_ref,
               const Eigen::Isometry3d& T0, const GreyImage& grey, const PinholeCamera& K,
               const DepthImage& frame_depth, const Eigen::Isometry3d* prior,
               const double* manhattan_offset_at_ref, double manhattan_sigma_rad) {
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
      NormalEquations ne = geometric_terms(cfg, src, ref, Tref_inv, o.T, lv, gate, R);
      const Eigen::Vector3d c0 = o.T.translation();
      const auto& H = ne.H;
      const int n_in = ne.n_in;
      const double sse = ne.sse, wsum = ne.wsum;
      if (lv >= cfg.photometric_from_level && !photo.empty())
        add_photometric_terms(cfg, ref, photo, o.T, grey, K, frame_depth, w_photo, &offset, &ne);
      const SolveSystem sys = constrained_system(cfg, ne, o.T, T_ref, prior, s_geo, manhattan_offset_at_ref,
                                                 manhattan_sigma_rad);
      const Eigen::Matrix<double, 6, 6>& H_solve = sys.H;
      const Eigen::Matrix<double, 6, 1>& g_solve = sys.g;
      const bool planar = sys.planar;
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

}  // namespace opo::tracking
