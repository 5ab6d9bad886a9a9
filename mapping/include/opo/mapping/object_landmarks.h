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
#include "opo/perception/rgbd.h"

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
  // A camera on a wheeled base on a flat floor with exact arm encoders (the simulator's robot):
  // only the yaw about the world's vertical axis and x, y of each pose move; height, roll and
  // pitch keep the tracker's (requires the world's z axis vertical).
  bool planar = false;
  // The caller hands each returned pose back to its tracker (Tracker::correct_last_pose), so the
  // next tracked pose moves from the returned one: the measured motion is taken from there.
  // False: the tracked poses form their own chain, unaffected by the corrections.
  bool corrections_fed_back = true;
  // A window solve moving any pose by more than this is rejected (the poses stay as they were).
  double max_step_m = 0.02;
  double max_step_rad = 0.01;
  int min_box_pixels = 400;         // smaller observed masks/boxes are too coarse to constrain a pose
  // Boxes wider or taller than this share of the image are skipped: the centre of a near, large
  // object's silhouette is far from the projection of its ellipsoid's outline (perspective).
  double max_box_fraction = 0.35;
};

struct ObservedBox {
  ImageBox box;
  int object_id = -1;  // map object id when known; -1: associate by overlap with the projections
};

// Observed boxes from a frame's instance mask: the bounding box of each instance's pixels, for
// instances neither cut by the border (frame.truncated_ids) nor occluded — an instance with a
// mask pixel next to another instance's pixel at least `occlusion_gap_m` nearer is skipped, since
// the occluder may cut its box. Returned with object_id -1 (associate by overlap); the mask
// instance id is in `instance_ids` when given.
std::vector<ObservedBox> unoccluded_mask_boxes(const RgbdFrame& frame, double occlusion_gap_m = 0.05,
                                               std::vector<int>* instance_ids = nullptr);

class LandmarkWindow {
 public:
  explicit LandmarkWindow(const LandmarkWindowConfig& config = LandmarkWindowConfig());

  // Adds the frame (its tracked pose; see corrections_fed_back) and optimises the window against the map objects' ellipsoids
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
    Eigen::Isometry3d T_returned = Eigen::Isometry3d::Identity();  // the estimate returned for it
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();      // tracked motion from the previous frame
    std::vector<std::pair<int, ImageBox>> boxes;  // associated object id, observed box
  };
  LandmarkWindowConfig cfg_;
  std::deque<Frame> frames_;
};

}  // namespace opo
