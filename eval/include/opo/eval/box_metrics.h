// Object accuracy metrics on gravity-aligned boxes (the paper's Table 1 measures).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "opo/core/box.h"

namespace opo {

// Exact 3-D IoU of two gravity-aligned boxes: footprint rectangles intersected by convex
// polygon clipping, times the vertical overlap.
double iou_3d(const GravityBox& a, const GravityBox& b);
// A gravity box with yaw + pi/2 and its x/y extents swapped is the same box: the one of the two
// descriptions of `estimate` whose yaw is nearest the truth's (modulo pi). Size IoU and
// rotation error compare that description.
GravityBox equivalent_box_nearest(const GravityBox& estimate, const GravityBox& truth);
// The paper's measure: IoU after aligning centre and orientation (sizes only).
double size_iou(const GravityBox& estimate, const GravityBox& truth);
double translation_error_m(const GravityBox& estimate, const GravityBox& truth);
// Yaw difference modulo the box's symmetry (pi; pi/2 when the true footprint is within 10 % of
// square), radians in [0, pi/2] (or [0, pi/4]).
double rotation_error_rad(const GravityBox& estimate, const GravityBox& truth);

// Area of the intersection of two convex polygons (counter-clockwise vertices).
double convex_intersection_area(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b);

}  // namespace opo
