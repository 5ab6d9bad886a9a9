// Outputs shared by `opo map` and `opo sim` (one objects.json schema).
#pragma once

#include "opo/core/json.h"
#include "opo/mapping/object_map.h"

namespace opo::apps {

// {"frame": "world", "objects": [{id, label, center, yaw_rad, extent, ellipsoid {center,
// rotation_xyzw, radii}, n_observations, n_points}], "clusters": [{id, object_ids, center,
// yaw_rad, extent}]}
json::Json object_map_json(const ObjectMap& objects);

}  // namespace opo::apps
