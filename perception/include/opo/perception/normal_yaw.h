// Yaw of vertical faces from surface normals: shared by the object models (an object's faces)
// and the tracker's structural yaw (the room's walls).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace opo {

// Yaw of an object's vertical faces from its surface normals: the horizontal directions of the
// normals tilted at most max_tilt_rad from horizontal, modulo a quarter turn (a box's four faces
// agree), at the peak of their histogram smoothed over +-window_rad and refined by the circular
// mean inside that window. A partial view of a box (two faces, part of a third) gives the
// faces' yaw where the smallest footprint of the points seen need not. `support`: the share of
// those normals inside the window around the yaw (2 window / 90 degrees for normals in every
// direction, 1 for a box's exact faces); `normals`: how many were horizontal enough. With
// mode_bandwidth_rad > 0 the yaw is then moved to the mode of the normals' yaws (mean shift,
// Gaussian kernel of that bandwidth); 0 keeps the window's mean.
struct NormalYaw {
  double yaw_rad = 0.0;  // in [0, 90) degrees
  double support = 0.0;
  int normals = 0;
};
NormalYaw dominant_normal_yaw(const std::vector<Eigen::Vector3f>& normals, double max_tilt_rad = 0.5236,
                              double window_rad = 0.0524, double mode_bandwidth_rad = 0.0087);

}  // namespace opo
