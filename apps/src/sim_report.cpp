#include "sim_report.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

#include "opo/sim/robot_body.h"

namespace opo::apps {

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

struct PaperRow {
  double iou_ours, iou_orbit, trans_ours, trans_orbit, rot_ours, rot_orbit, path_ours, path_orbit, plan_ours,
      exec_ours, time_orbit, ate_ours, ate_orbit;
};

// docs/design.md "Paper results to compare against" (Gazebo; compare ratios).
const std::map<std::string, PaperRow>& paper_rows() {
  static const std::map<std::string, PaperRow> rows = {
      {"suv", {0.795, 0.758, 0.141, 0.314, 7.3, 17.2, 40.8, 43.0, 5.3, 109, 170, 0.105, 0.111}},
      {"bedroom", {0.769, 0.649, 0.189, 0.327, 9.9, 36.4, 18.5, 20.7, 9.2, 330, 487, 0.075, 0.086}},
      {"living_room", {0.694, 0.502, 0.152, 0.362, 8.9, 30.1, 27.4, 31.5, 14.8, 431, 672, 0.075, 0.093}},
  };
  return rows;
}

std::string fmt(double v, int prec = 3) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(prec) << v;
  return os.str();
}

}  // namespace

std::vector<unsigned char> render_sim_png(const Scene& scene, const std::vector<const SimRun*>& runs,
                                          const std::string& title) {
  const double margin = 0.5;
  const Eigen::Vector2d lo = scene.room_min - Eigen::Vector2d::Constant(margin);
  const Eigen::Vector2d hi = scene.room_max + Eigen::Vector2d::Constant(margin);
  const double ppm = std::min(900.0 / (hi.x() - lo.x()), 900.0 / (hi.y() - lo.y()));
  const int W = static_cast<int>((hi.x() - lo.x()) * ppm), H = static_cast<int>((hi.y() - lo.y()) * ppm) + 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>((p.x() - lo.x()) * ppm), static_cast<int>(60 + (hi.y() - p.y()) * ppm));
  };
  auto draw_box = [&](const GravityBox& b, const cv::Scalar& col, int thick) {
    const auto c = b.corners();
    std::vector<cv::Point> poly = {px(c[0].head<2>()), px(c[1].head<2>()), px(c[3].head<2>()), px(c[2].head<2>())};
    cv::polylines(img, poly, true, col, thick, cv::LINE_AA);
  };
  if (scene.room_is_rectangle) {
    cv::rectangle(img, px(scene.room_min), px(scene.room_max), cv::Scalar(60, 60, 60), 3);
  } else {
    std::vector<cv::Point> outline;
    for (const Eigen::Vector2d& v : scene.room_polygon) outline.push_back(px(v));
    cv::polylines(img, outline, true, cv::Scalar(60, 60, 60), 3);
  }
  for (const auto& o : scene.objects) {
    draw_box(o.truth, cv::Scalar(60, 170, 60), 3);
    cv::putText(img, o.id, px(o.truth.center.head<2>()) + cv::Point(-20, 0), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(40, 120, 40), 1, cv::LINE_AA);
  }
  const cv::Scalar colours[] = {cv::Scalar(220, 90, 0), cv::Scalar(0, 80, 230)};  // BGR: blue opo, red orbit
  int k = 0;
  std::string legend = "green: true boxes";
  for (const SimRun* r : runs) {
    const cv::Scalar col = colours[k++ % 2];
    for (std::size_t i = 1; i < r->frames.size(); ++i)
      cv::line(img, px(r->frames[i - 1].config_true.head<2>()), px(r->frames[i].config_true.head<2>()), col, 2, cv::LINE_AA);
    for (const auto& o : r->objects->objects()) draw_box(o.box, col, 1);
    legend += std::string("   ") + (k == 1 ? "blue: " : "red: ") + r->method + " path + boxes";
  }
  cv::circle(img, px(scene.start.head<2>()), 6, cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(img, title, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, legend + "   dot: start", cv::Point(8, 46), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  std::vector<unsigned char> png;
  cv::imencode(".png", img, png);
  return png;
}

std::string sim_summary_table(const std::vector<SimMetrics>& ms) {
  std::ostringstream os;
  os << "method  size IoU  3D IoU  trans err m  rot err deg  missed  path m  plan s  exec s  self-obs  complete  "
        "collisions  contacts  ATE m\n";
  for (const auto& m : ms) {
    os << std::left << std::setw(8) << m.method << std::right << std::setw(8) << fmt(m.score.mean_size_iou)
       << std::setw(8) << fmt(m.score.mean_iou_3d) << std::setw(13) << fmt(m.score.mean_trans_err_m)
       << std::setw(13) << fmt(m.score.mean_rot_err_rad * kRadToDeg, 1) << std::setw(8) << m.score.missed
       << std::setw(8) << fmt(m.chassis_path_length_m, 2) << std::setw(8) << fmt(m.planning_time_s, 1)
       << std::setw(8) << fmt(m.execution_time_s, 1) << std::setw(10) << fmt(m.self_observation_frame_rate)
       << std::setw(10) << fmt(m.complete_view_frame_rate) << std::setw(12) << m.collision_frames << std::setw(10) << m.contacts << std::setw(7)
       << fmt(m.ate_rmse_m, 3) << "\n";
  }
  return os.str();
}

std::string sim_report_markdown(const Scene& scene, const std::vector<SimMetrics>& ms, const std::string& figure) {
  std::ostringstream os;
  const SimMetrics* ours = nullptr;
  const SimMetrics* orbit = nullptr;
  for (const auto& m : ms) (m.method == "opo" ? ours : orbit) = &m;
  const auto it = paper_rows().find(scene.name);
  const PaperRow* p = it == paper_rows().end() ? nullptr : &it->second;
  os << "# opo sim: " << scene.name << "\n\n";
  if (!ms.empty() && ms.front().fidelity != "full")
    os << "**Fidelity: " << ms.front().fidelity << ".** A reduced preset for fast iteration: do not report these figures.\n\n";
  os
     << "Closed loop (look around, then plan and execute an observation of the nearest unexplored cluster until "
        "every cluster is observed) with the optimised method (ours, `opo`) and the orbiting baseline (`orbit`). "
        "Mapping used the "
     << (ms.empty() || ms.front().true_poses ? "true" : "estimated") << " camera poses. The paper's numbers come from "
     << "Gazebo with Mask R-CNN; this simulator differs, so compare ratios, not absolute values.\n\n";
  auto ratio = [](double a, double b) { return b != 0 ? fmt(a / b, 2) : std::string("-"); };
  os << "## Table 1. Object modelling\n\n"
     << "| measure | ours | orbiting | ours / orbiting | paper ours | paper orbiting | paper ratio |\n"
     << "|---|---|---|---|---|---|---|\n";
  if (ours && orbit) {
    os << "| size IoU (centre and orientation aligned) | " << fmt(ours->score.mean_size_iou) << " | "
       << fmt(orbit->score.mean_size_iou) << " | " << ratio(ours->score.mean_size_iou, orbit->score.mean_size_iou)
       << " | " << (p ? fmt(p->iou_ours) : "-") << " | " << (p ? fmt(p->iou_orbit) : "-") << " | "
       << (p ? ratio(p->iou_ours, p->iou_orbit) : "-") << " |\n";
    os << "| 3D IoU (oriented, not aligned) | " << fmt(ours->score.mean_iou_3d) << " | " << fmt(orbit->score.mean_iou_3d)
       << " | " << ratio(ours->score.mean_iou_3d, orbit->score.mean_iou_3d) << " | - | - | - |\n";
    os << "| translation error (m) | " << fmt(ours->score.mean_trans_err_m) << " | "
       << fmt(orbit->score.mean_trans_err_m) << " | "
       << ratio(ours->score.mean_trans_err_m, orbit->score.mean_trans_err_m) << " | "
       << (p ? fmt(p->trans_ours) : "-") << " | " << (p ? fmt(p->trans_orbit) : "-") << " | "
       << (p ? ratio(p->trans_ours, p->trans_orbit) : "-") << " |\n";
    os << "| rotation error (deg) | " << fmt(ours->score.mean_rot_err_rad * kRadToDeg, 1) << " | "
       << fmt(orbit->score.mean_rot_err_rad * kRadToDeg, 1) << " | "
       << ratio(ours->score.mean_rot_err_rad, orbit->score.mean_rot_err_rad) << " | "
       << (p ? fmt(p->rot_ours, 1) : "-") << " | " << (p ? fmt(p->rot_orbit, 1) : "-") << " | "
       << (p ? ratio(p->rot_ours, p->rot_orbit) : "-") << " |\n";
    os << "| objects missed | " << ours->score.missed << " | " << orbit->score.missed << " | | | | |\n\n";
    os << "## Table 2. Travel distance and motion time\n\n"
       << "| measure | ours | orbiting | ours / orbiting | paper ours | paper orbiting | paper ratio |\n"
       << "|---|---|---|---|---|---|---|\n";
    os << "| chassis path (m) | " << fmt(ours->chassis_path_length_m, 2) << " | " << fmt(orbit->chassis_path_length_m, 2)
       << " | " << ratio(ours->chassis_path_length_m, orbit->chassis_path_length_m) << " | "
       << (p ? fmt(p->path_ours, 1) : "-") << " | " << (p ? fmt(p->path_orbit, 1) : "-") << " | "
       << (p ? ratio(p->path_ours, p->path_orbit) : "-") << " |\n";
    os << "| motion time (s), planning + execution | " << fmt(ours->planning_time_s, 1) << " + "
       << fmt(ours->execution_time_s, 1) << " | " << fmt(orbit->planning_time_s + orbit->execution_time_s, 1) << " | "
       << ratio(ours->planning_time_s + ours->execution_time_s, orbit->planning_time_s + orbit->execution_time_s)
       << " | " << (p ? fmt(p->plan_ours, 1) + " + " + fmt(p->exec_ours, 0) : "-") << " | "
       << (p ? fmt(p->time_orbit, 0) : "-") << " | " << (p ? ratio(p->plan_ours + p->exec_ours, p->time_orbit) : "-")
       << " |\n";
    os << "| frames with robot pixels (self-observation rate) | " << fmt(ours->self_observation_frame_rate) << " | "
       << fmt(orbit->self_observation_frame_rate) << " | | | | |\n";
    os << "| frames with the target entirely in the image | " << fmt(ours->complete_view_frame_rate) << " | "
       << fmt(orbit->complete_view_frame_rate) << " | | | | |\n";
    os << "| plans stopped by contact with a wall or furniture | " << ours->contacts << " | " << orbit->contacts
       << " | | | | |\n";
    os << "| frames with the chassis inside furniture | " << ours->collision_frames << " | "
       << orbit->collision_frames << " | | | | |\n";
    os << "| frames with the arm or camera through the floor | " << ours->floor_contact_frames << " | "
       << orbit->floor_contact_frames << " | | | | |\n\n";
  }
  if (ours && orbit) {
    os << "## Table 3. Localisation (camera trajectory used for mapping vs truth)\n\n"
       << "| measure | ours | orbiting | ours / orbiting | paper ours | paper orbiting | paper ratio |\n"
       << "|---|---|---|---|---|---|---|\n";
    os << "| ATE RMSE (m), rigid alignment | " << fmt(ours->ate_rmse_m, 4) << " | " << fmt(orbit->ate_rmse_m, 4) << " | "
       << ratio(ours->ate_rmse_m, orbit->ate_rmse_m) << " | " << (p ? fmt(p->ate_ours) : "-") << " | "
       << (p ? fmt(p->ate_orbit) : "-") << " | " << (p ? ratio(p->ate_ours, p->ate_orbit) : "-") << " |\n";
    os << "| ATE max (m) | " << fmt(ours->ate_max_m, 4) << " | " << fmt(orbit->ate_max_m, 4) << " | | | | |\n";
    os << "| RPE over 1 s (m / deg) | " << fmt(ours->rpe_1s_trans_m, 4) << " / " << fmt(ours->rpe_1s_rot_deg, 2) << " | "
       << fmt(orbit->rpe_1s_trans_m, 4) << " / " << fmt(orbit->rpe_1s_rot_deg, 2) << " | | | | |\n";
    os << "| odometry only: ATE RMSE (m) | " << fmt(ours->odometry_ate_rmse_m, 4) << " | "
       << fmt(orbit->odometry_ate_rmse_m, 4) << " | " << ratio(ours->odometry_ate_rmse_m, orbit->odometry_ate_rmse_m)
       << " | | | |\n";
    os << "| tracking fallback frames (not mapped) | " << ours->tracking_fallbacks << " | " << orbit->tracking_fallbacks
       << " | | | | |\n";
    os << "| odometry-only frames (new ground, mapped) | " << ours->tracking_odometry_only << " | "
       << orbit->tracking_odometry_only << " | | | | |\n";
    os << "| frames with the structural yaw (walls' directions) | " << ours->tracking_structural_yaw << " | "
       << orbit->tracking_structural_yaw << " | | | | |\n";
    os << "| frames with the structural position (walls' offsets) | " << ours->tracking_wall_position << " | "
       << orbit->tracking_wall_position << " | | | | |\n";
    os << "\n";
  }
  os << "Both runs share the initial look-around (" << (ms.empty() ? 0.0 : ms.front().look_around_time_s)
     << " s, not counted above).\n\n## Per object\n\n| method | object | size IoU | 3D IoU | trans err m | rot err deg |\n"
     << "|---|---|---|---|---|---|\n";
  for (const auto& m : ms)
    for (const auto& o : m.score.objects)
      os << "| " << m.method << " | " << o.truth_id << " | " << fmt(o.size_iou) << " | " << fmt(o.iou_3d) << " | "
         << (o.estimate_id ? fmt(o.trans_err_m) : "missed") << " | "
         << (o.estimate_id ? fmt(o.rot_err_rad * kRadToDeg, 1) : "missed") << " |\n";
  os << "\n## Figure\n\n![top view](" << figure << ")\n\nTop view: true boxes green, ours blue, orbiting red "
     << "(paths and estimated boxes).\n";
  return os.str();
}

}  // namespace opo::apps
