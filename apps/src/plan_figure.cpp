#include "plan_figure.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace opo::apps {

std::vector<unsigned char> render_plan_png(const Kinematics& kin, const Plan& plan,
                                           const ObservationTarget& target,
                                           const PlanMetrics& m, const std::string& title) {
  constexpr int kMap = 720, kStrip = 350, kH = 760;
  cv::Mat img(kH, kMap + kStrip, CV_8UC3, cv::Scalar(255, 255, 255));
  const Trajectory& tr = plan.trajectory;
  // World bounds: path, camera and object.
  Eigen::Vector2d lo = target.box.center.head<2>(), hi = lo;
  std::vector<KinematicState> ks;
  for (const auto& s : tr.states) {
    ks.push_back(kin.compute(state_config(s)));
    lo = lo.cwiseMin(s.head<2>());
    hi = hi.cwiseMax(s.head<2>());
  }
  for (const auto& c : target.box.corners()) {
    lo = lo.cwiseMin(c.head<2>());
    hi = hi.cwiseMax(c.head<2>());
  }
  const Eigen::Vector2d mid = 0.5 * (lo + hi);
  const double span = std::max((hi - lo).maxCoeff() + 1.0, 1.0);
  const double scale = (kMap - 60) / span;
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(kMap / 2 + (p.x() - mid.x()) * scale),
                     static_cast<int>(kH / 2 + 20 - (p.y() - mid.y()) * scale));
  };
  // Grid every metre.
  for (double x = std::floor(mid.x() - span); x <= mid.x() + span; x += 1.0)
    cv::line(img, px({x, mid.y() - span}), px({x, mid.y() + span}), cv::Scalar(235, 235, 235), 1);
  for (double y = std::floor(mid.y() - span); y <= mid.y() + span; y += 1.0)
    cv::line(img, px({mid.x() - span, y}), px({mid.x() + span, y}), cv::Scalar(235, 235, 235), 1);
  cv::rectangle(img, cv::Rect(kMap, 0, kStrip, kH), cv::Scalar(255, 255, 255), cv::FILLED);
  // Object box and ellipsoid footprint.
  std::vector<cv::Point> box;
  const auto corners = target.box.corners();
  for (int i : {0, 1, 3, 2}) box.push_back(px(corners[i].head<2>()));
  cv::fillConvexPoly(img, box, cv::Scalar(200, 220, 255));
  cv::polylines(img, box, true, cv::Scalar(0, 90, 200), 2, cv::LINE_AA);
  std::vector<cv::Point> ell;
  for (int i = 0; i < 90; ++i) ell.push_back(px(target.ellipsoid.surface_point(2 * M_PI * i / 90, 0).head<2>()));
  cv::polylines(img, ell, true, cv::Scalar(0, 140, 255), 1, cv::LINE_AA);
  // Camera frustums (top view) every few states.
  const PinholeCamera& cam = kin.robot().camera.intrinsics;
  const int every = std::max(1, tr.size() / 24);
  for (int i = 0; i < tr.size(); i += every) {
    const Eigen::Isometry3d& T = ks[i].T_world_camera;
    const double d = 0.6;
    const Eigen::Vector3d a = T * cam.backproject({0, cam.cy}, d), b = T * cam.backproject({double(cam.width), cam.cy}, d);
    std::vector<cv::Point> tri = {px(T.translation().head<2>()), px(a.head<2>()), px(b.head<2>())};
    const bool ok = i < static_cast<int>(m.state_complete.size()) && m.state_complete[i];
    cv::polylines(img, tri, true, ok ? cv::Scalar(60, 160, 60) : cv::Scalar(60, 60, 220), 1, cv::LINE_AA);
  }
  // Chassis and camera paths.
  for (int i = 1; i < tr.size(); ++i) {
    cv::line(img, px(tr.states[i - 1].head<2>()), px(tr.states[i].head<2>()), cv::Scalar(40, 40, 40), 2, cv::LINE_AA);
    cv::line(img, px(ks[i - 1].T_world_camera.translation().head<2>()),
             px(ks[i].T_world_camera.translation().head<2>()), cv::Scalar(200, 120, 0), 1, cv::LINE_AA);
  }
  if (tr.size() > 0) cv::circle(img, px(tr.states[0].head<2>()), 6, cv::Scalar(0, 160, 0), cv::FILLED);
  // Scale bar.
  cv::line(img, cv::Point(20, kH - 20), cv::Point(20 + static_cast<int>(scale), kH - 20), cv::Scalar(0, 0, 0), 2);
  cv::putText(img, "1 m", cv::Point(24, kH - 28), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, title, cv::Point(12, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "black: chassis path, blue: camera path, green/red: frustum complete/incomplete",
              cv::Point(12, 46), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);

  // Side strip: per-state bars.
  const int x0 = kMap + 20, w = kStrip - 40;
  auto strip = [&](int y, const std::string& label, auto&& value_of, double vmax, cv::Scalar color) {
    cv::putText(img, label, cv::Point(x0, y - 6), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::rectangle(img, cv::Rect(x0, y, w, 120), cv::Scalar(180, 180, 180), 1);
    const int n = tr.size();
    for (int i = 0; i < n; ++i) {
      const double v = std::clamp(value_of(i) / vmax, 0.0, 1.0);
      const int xa = x0 + i * w / std::max(1, n), xb = x0 + (i + 1) * w / std::max(1, n);
      cv::rectangle(img, cv::Point(xa, y + 120 - static_cast<int>(v * 118)), cv::Point(std::max(xa, xb - 1), y + 119), color, cv::FILLED);
    }
  };
  auto b2d = [](const std::vector<bool>& v, int i) { return i < static_cast<int>(v.size()) && v[i] ? 1.0 : 0.0; };
  strip(90, "complete view (per state)", [&](int i) { return b2d(m.state_complete, i); }, 1.0, cv::Scalar(60, 160, 60));
  strip(270, "self-observation (per state)", [&](int i) { return b2d(m.state_self_observed, i); }, 1.0, cv::Scalar(60, 60, 220));
  const double vmax = std::max(0.1, kin.robot().camera.max_linear_speed_mps * 1.2);
  strip(450, "camera speed (0.." + std::to_string(vmax).substr(0, 4) + " m/s)",
        [&](int i) { return i < static_cast<int>(m.state_camera_speed_mps.size()) ? m.state_camera_speed_mps[i] : 0.0; },
        vmax, cv::Scalar(200, 120, 0));
  char buf[160];
  std::snprintf(buf, sizeof(buf), "completeness %.3f  self-obs %.3f", m.completeness_rate, m.self_observation_rate);
  cv::putText(img, buf, cv::Point(x0, 620), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  std::snprintf(buf, sizeof(buf), "path %.2f m  exec %.1f s  plan %.3f s", m.chassis_path_length_m, m.execution_time_s, m.planning_time_s);
  cv::putText(img, buf, cv::Point(x0, 645), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  std::snprintf(buf, sizeof(buf), "collisions %d  max cam %.2f m/s", m.collision_count, m.max_camera_speed_mps);
  cv::putText(img, buf, cv::Point(x0, 670), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);

  std::vector<unsigned char> png;
  cv::imencode(".png", img, png);
  return png;
}

}  // namespace opo::apps
