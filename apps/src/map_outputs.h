// Outputs shared by `opo map` and `opo sim` (one objects.json schema).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "opo/core/json.h"
#include "opo/core/output_set.h"
#include "opo/mapping/object_map.h"
#include "opo/mapping/occupancy_map.h"

namespace opo::apps {

// {"frame": "world", "objects": [{id, label, center, yaw_rad, extent, ellipsoid {center,
// rotation_xyzw, radii}, n_observations, n_points}], "clusters": [{id, object_ids, center,
// yaw_rad, extent}]}
json::Json object_map_json(const ObjectMap& objects);

// The map's exports, into the output set: map.pcd and map.ply (occupied voxel centres with their
// fused colour), objects/<id>.ply (each object's points, coloured by the map's voxel there) and
// ellipsoids.ply (every object's ellipsoid as a triangle mesh, its vertices carrying the object's
// id as the int property object_id).
Status write_map_exports(const OutputSet& set, const OccupancyMap& occ, const ObjectMap& objects);

// A chassis path drawn over the map (a plan), labelled at its start.
struct MapFigurePath {
  std::vector<Eigen::Vector2d> xy;
  std::string label;
};

// Top view: occupied voxels above min_z (grey by height), object boxes (red) and ellipsoids
// (orange), the camera path (blue line), the plans' chassis paths (coloured, a dot at each
// start), 1 m scale.
std::vector<unsigned char> render_map_png(
    const OccupancyMap& occ, const ObjectMap& objects, const std::vector<Eigen::Isometry3d>& path,
    const std::vector<MapFigurePath>& plans = {},
    const std::string& title = "opo map: occupancy (grey), object boxes (red), ellipsoids (orange), camera path",
    double min_z = -1e300);

}  // namespace opo::apps
