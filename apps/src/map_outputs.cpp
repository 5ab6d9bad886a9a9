#include "map_outputs.h"

namespace opo::apps {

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

}  // namespace opo::apps
