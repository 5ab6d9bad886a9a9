// Object landmarks for tracking (issue 6, paper §7.1): a sliding window over the last camera
// poses, optimised with Ceres. Factors: the tracker's relative motion between consecutive poses
// (fixed sigmas), a soft prior holding the oldest pose, and for every object observed in a frame
// its 2-D box centre against the centre of the box of the map object's ellipsoid projected with
// the dual-quadric projection of the planner's completeness factor (core/ellipsoid.h; centres
// only: an inscribed ellipsoid's outline is smaller than the object's, so box sides would pull
// the camera towards it). Good object models pull
// the poses towards consistency with them; bad ones (an ellipsoid much smaller than the object)
// bias them — the weight is a config value and the effect is measured, not assumed.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <deque>
#include <map>
#include <vector>

#include "opo/core/camera.h"
#include "opo/core/ellipsoid.h"

namespace opo {

struct LandmarkWindowConfig {
  int window = 8;                   // poses
  double box_sigma_px = 10.0;       // observed box side vs projected ellipsoid box
  double huber_px = 20.0;           // robust loss on the box residuals (in pixels)
  double motion_sigma_m = 0.01;     // relative motion between consecutive poses
  double motion_sigma_rad = 0.01;
  double anchor_sigma_m = 0.03;     // soft prior holding the oldest pose of the window
  double anchor_sigma_rad = 0.02;
  int max_iterations = 10;
  double min_box_overlap = 0.3;     // IoU of observed vs projected box to associate them
  double border_px = 8.0;           // observed boxes touching the border (truncated) are skipped
};

struct ObservedBox {
  ImageBox box;
  int object_id = -1;  // map object id when known; -1: associate by overlap with the projections
};

class LandmarkWindow {
 public:
  explicit LandmarkWindow(const LandmarkWindowConfig& config = LandmarkWindowConfig());

  // Adds the frame (its tracked pose) and optimises the window against the map objects' ellipsoids
  // (id -> ellipsoid, only objects with good models should be given). Returns the corrected pose
  // of this frame; `used_boxes` (optional) receives the number of box factors.
  Eigen::Isometry3d add_and_optimise(const Eigen::Isometry3d& T_world_camera_tracked,
                                     const std::vector<ObservedBox>& boxes,
                                     const std::map<int, Ellipsoid>& objects, const PinholeCamera& camera,
                                     int* used_boxes = nullptr);
  // A frame the tracker could not place breaks the motion chain: the window restarts.
  void reset();

 private:
  struct Frame {
    Eigen::Isometry3d T_tracked, T;  // as tracked; current estimate
    std::vector<std::pair<int, ImageBox>> boxes;  // associated object id, observed box
  };
  LandmarkWindowConfig cfg_;
  std::deque<Frame> frames_;
};

}  // namespace opo
