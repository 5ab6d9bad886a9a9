#include "opo/eval/trajectory_metrics.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace opo {

std::vector<std::pair<std::size_t, std::size_t>> associate_by_time(const std::vector<double>& a,
                                                                   const std::vector<double>& b, double max_dt) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  std::size_t j = 0;
  for (std::size_t i = 0; i < a.size() && !b.empty(); ++i) {
    while (j + 1 < b.size() && std::abs(b[j + 1] - a[i]) <= std::abs(b[j] - a[i])) ++j;
    if (std::abs(b[j] - a[i]) <= max_dt && (out.empty() || out.back().second != j)) out.emplace_back(i, j);
  }
  return out;
}

Eigen::Isometry3d umeyama_rigid(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
  const std::size_t n = std::min(from.size(), to.size());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (n == 0) return T;
  Eigen::Vector3d mf = Eigen::Vector3d::Zero(), mt = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    mf += from[i];
    mt += to[i];
  }
  mf /= double(n);
  mt /= double(n);
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();  // cross-covariance
  for (std::size_t i = 0; i < n; ++i) S += (to[i] - mt) * (from[i] - mf).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;  // no reflection
  T.linear() = svd.matrixU() * D * svd.matrixV().transpose();
  T.translation() = mt - T.linear() * mf;
  return T;
}

Result<AteResult> absolute_trajectory_error(const std::vector<double>& tt, const std::vector<Eigen::Isometry3d>& truth,
                                            const std::vector<double>& et, const std::vector<Eigen::Isometry3d>& est,
                                            double max_dt) {
  if (tt.size() != truth.size() || et.size() != est.size())
    return Status::invalid_argument("ATE: timestamps and poses differ in count");
  const auto pairs = associate_by_time(et, tt, max_dt);
  if (pairs.size() < 3)
    return Status::invalid_argument("ATE: only " + std::to_string(pairs.size()) +
                                    " poses associate with the ground truth within " + std::to_string(max_dt) + " s");
  std::vector<Eigen::Vector3d> from, to;
  for (const auto& [i, j] : pairs) {
    from.push_back(est[i].translation());
    to.push_back(truth[j].translation());
  }
  AteResult r;
  r.pairs = static_cast<int>(pairs.size());
  r.alignment = umeyama_rigid(from, to);
  std::vector<double> e;
  double sq = 0;
  for (std::size_t k = 0; k < from.size(); ++k) {
    e.push_back((r.alignment * from[k] - to[k]).norm());
    sq += e.back() * e.back();
    r.mean_m += e.back();
    r.max_m = std::max(r.max_m, e.back());
  }
  r.rmse_m = std::sqrt(sq / e.size());
  r.mean_m /= e.size();
  std::sort(e.begin(), e.end());
  r.median_m = e.size() % 2 ? e[e.size() / 2] : 0.5 * (e[e.size() / 2 - 1] + e[e.size() / 2]);
  return r;
}

RpeResult relative_pose_error(const std::vector<double>& tt, const std::vector<Eigen::Isometry3d>& truth,
                              const std::vector<double>& et, const std::vector<Eigen::Isometry3d>& est, double delta_s,
                              double max_dt) {
  RpeResult r;
  const auto pairs = associate_by_time(et, tt, max_dt);
  double st = 0, sr = 0;
  for (std::size_t a = 0, b = 0; a < pairs.size(); ++a) {
    b = std::max(b, a + 1);
    while (b < pairs.size() && et[pairs[b].first] < et[pairs[a].first] + delta_s - 1e-9) ++b;
    if (b >= pairs.size()) break;
    const Eigen::Isometry3d de = est[pairs[a].first].inverse() * est[pairs[b].first];
    const Eigen::Isometry3d dt = truth[pairs[a].second].inverse() * truth[pairs[b].second];
    const Eigen::Isometry3d err = dt.inverse() * de;
    st += err.translation().squaredNorm();
    const double ang = Eigen::AngleAxisd(err.linear()).angle() * 180.0 / 3.14159265358979323846;
    sr += ang * ang;
    ++r.pairs;
  }
  if (r.pairs > 0) {
    r.trans_rmse_m = std::sqrt(st / r.pairs);
    r.rot_rmse_deg = std::sqrt(sr / r.pairs);
  }
  return r;
}

}  // namespace opo
