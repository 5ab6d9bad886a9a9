#include "map_outputs.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "opo/perception/cloud.h"

namespace opo::apps {

Status write_map_exports(const OutputSet& set, const OccupancyMap& occ, const ObjectMap& objects) {
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : occ.occupied_centers()) points.push_back(p.cast<float>());
  const std::vector<std::uint32_t> colours = occ.occupied_colours();
  if (Status s = write_points_pcd(points, set.path("map.pcd"), &colours); !s) return s;
  if (Status s = write_points_ply(points, set.path("map.ply"), &colours); !s) return s;
  set.path("objects/");  // the folder, also when there are no objects
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::int32_t> ids;
  std::vector<std::array<std::int32_t, 3>> triangles;
  constexpr int kStacks = 12, kSlices = 24;
  for (const auto& ob : objects.objects()) {
    std::vector<std::uint32_t> rgb;
    for (const auto& p : ob.points) rgb.push_back(occ.colour_at(p.cast<double>()));
    if (Status s = write_points_ply(ob.points, set.path("objects/" + std::to_string(ob.id) + ".ply"), &rgb); !s) return s;
    // UV sphere: the poles and kStacks - 1 rings of kSlices vertices.
    const std::int32_t base = static_cast<std::int32_t>(vertices.size());
    auto at = [&](double elevation, double azimuth) {
      const Eigen::Vector3d u(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
      vertices.push_back((ob.ellipsoid.center + ob.ellipsoid.rotation * ob.ellipsoid.radii.cwiseProduct(u)).cast<float>());
      ids.push_back(ob.id);
    };
    at(-M_PI / 2, 0.0);
    for (int i = 1; i < kStacks; ++i)
      for (int j = 0; j < kSlices; ++j) at(-M_PI / 2 + M_PI * i / kStacks, 2 * M_PI * j / kSlices);
    at(M_PI / 2, 0.0);
    auto ring = [&](int i, int j) { return base + 1 + (i - 1) * kSlices + (j % kSlices); };
    const std::int32_t top = base + 1 + (kStacks - 1) * kSlices;
    for (int j = 0; j < kSlices; ++j) {
      triangles.push_back({base, ring(1, j + 1), ring(1, j)});
      triangles.push_back({top, ring(kStacks - 1, j), ring(kStacks - 1, j + 1)});
      for (int i = 1; i + 1 < kStacks; ++i) {
        triangles.push_back({ring(i, j), ring(i, j + 1), ring(i + 1, j + 1)});
        triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i + 1, j)});
      }
    }
  }
  return write_mesh_ply(vertices, ids, "object_id", triangles, set.path("ellipsoids.ply"));
}

json::Json object_map_json(const ObjectMap& objects) {
  json::Json j;
  j["frame"] = "world";
  j["objects"] = json::Json::array();
  for (const auto& ob : objects.objects()) {
    const Eigen::Quaterniond q(ob.ellipsoid.rotation);
    j["objects"].push_back({{"id", std::to_string(ob.id)},
                            {"label", ob.label},
                            {"center", json::from_vector(ob.box.center)},
                            {"yaw_rad", ob.box.yaw_rad},
                            {"extent", json::from_vector(ob.box.extent)},
                            {"ellipsoid",
                             {{"center", json::from_vector(ob.ellipsoid.center)},
                              {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}},
                              {"radii", json::from_vector(ob.ellipsoid.radii)}}},
                            {"n_observations", ob.n_observations},
                            {"n_points", ob.points.size()},
                            {"box_from", ob.fitted_from_sdf ? "sdf" : "points"},
                            {"yaw_from", ob.yaw_from_faces ? "faces" : "footprint"},
                            {"face_support", ob.face_support}});
  }
  j["clusters"] = json::Json::array();
  for (const auto& c : objects.clusters()) {
    json::Json ids = json::Json::array();
    for (int id : c.object_ids) ids.push_back(std::to_string(id));
    j["clusters"].push_back({{"id", c.id}, {"object_ids", ids}, {"center", json::from_vector(c.box.center)},
                             {"yaw_rad", c.box.yaw_rad}, {"extent", json::from_vector(c.box.extent)}});
  }
  return j;
}

std::vector<unsigned char> render_map_png(const OccupancyMap& occ, const ObjectMap& objects,
                                          const std::vector<Eigen::Isometry3d>& path, const std::vector<MapFigurePath>& plans,
                                          const std::string& title, double min_z) {
  std::vector<Eigen::Vector3d> occupied;
  for (const auto& p : occ.occupied_centers())
    if (p.z() >= min_z) occupied.push_back(p);
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const auto& p : occupied) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  for (const auto& T : path) {
    lo = lo.cwiseMin(T.translation().head<2>());
    hi = hi.cwiseMax(T.translation().head<2>());
  }
  for (const auto& p : plans)
    for (const auto& q : p.xy) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  if (lo.x() > hi.x()) lo = hi = Eigen::Vector2d::Zero();
  const int S = 800;
  const double span = std::max((hi - lo).maxCoeff(), 1.0) * 1.1;
  const Eigen::Vector2d mid = 0.5 * (lo + hi);
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(S / 2 + (p.x() - mid.x()) / span * S), static_cast<int>(S / 2 - (p.y() - mid.y()) / span * S));
  };
  cv::Mat img(S, S, CV_8UC3, cv::Scalar(255, 255, 255));
  for (const auto& p : occupied) {
    const double shade = std::clamp(200.0 - 60.0 * p.z(), 60.0, 220.0);
    cv::circle(img, px(p.head<2>()), 1, cv::Scalar(shade, shade, shade), cv::FILLED);
  }
  for (const auto& o : objects.objects()) {
    const auto c = o.box.corners();
    std::vector<cv::Point> poly = {px(c[0].head<2>()), px(c[1].head<2>()), px(c[3].head<2>()), px(c[2].head<2>())};
    cv::polylines(img, poly, true, cv::Scalar(0, 90, 220), 2, cv::LINE_AA);
    std::vector<cv::Point> ell;
    for (int i = 0; i < 72; ++i) ell.push_back(px(o.ellipsoid.surface_point(2 * M_PI * i / 72, 0).head<2>()));
    cv::polylines(img, ell, true, cv::Scalar(0, 160, 255), 1, cv::LINE_AA);
    cv::putText(img, o.label + " " + std::to_string(o.id), px(o.box.center.head<2>()), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 60, 160), 1, cv::LINE_AA);
  }
  for (std::size_t i = 1; i < path.size(); ++i)
    cv::line(img, px(path[i - 1].translation().head<2>()), px(path[i].translation().head<2>()), cv::Scalar(200, 120, 0), 2, cv::LINE_AA);
  const cv::Scalar plan_colours[] = {cv::Scalar(40, 160, 40), cv::Scalar(160, 40, 160), cv::Scalar(40, 40, 200),
                                     cv::Scalar(160, 120, 40)};
  for (std::size_t k = 0; k < plans.size(); ++k) {
    const cv::Scalar col = plan_colours[k % 4];
    for (std::size_t i = 1; i < plans[k].xy.size(); ++i)
      cv::line(img, px(plans[k].xy[i - 1]), px(plans[k].xy[i]), col, 2, cv::LINE_AA);
    if (!plans[k].xy.empty()) {
      cv::circle(img, px(plans[k].xy.front()), 5, col, cv::FILLED, cv::LINE_AA);
      cv::putText(img, plans[k].label, px(plans[k].xy.front()) + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.45, col, 1,
                  cv::LINE_AA);
    }
  }
  cv::putText(img, title, cv::Point(10, 20),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  const int m_px = static_cast<int>(S / span);
  cv::line(img, cv::Point(20, S - 20), cv::Point(20 + m_px, S - 20), cv::Scalar(0, 0, 0), 2);
  cv::putText(img, "1 m", cv::Point(24, S - 28), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
  std::vector<unsigned char> png;
  cv::imencode(".png", img, png);
  return png;
}

}  // namespace opo::apps
