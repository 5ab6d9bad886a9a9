// Pinhole camera in the optical frame (x right, y down, z forward), image boxes, FOV box.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>

#include "opo/core/status.h"

namespace opo {

struct PinholeCamera {
  double fx = 554.254691191187;
  double fy = 554.254691191187;
  double cx = 320.5;
  double cy = 240.5;
  int width = 640;
  int height = 480;

  Eigen::Matrix3d K() const;
  // Pixel of a point in the camera frame; nullopt when z <= min_depth_m.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_camera,
                                         double min_depth_m = 1e-9) const;
  // Point in the camera frame at axial depth z (metres) through pixel (u, v).
  Eigen::Vector3d backproject(const Eigen::Vector2d& uv_px, double depth_m) const;
  bool in_image(const Eigen::Vector2d& uv_px) const;
  double horizontal_fov_rad() const;
  double vertical_fov_rad() const;
  // Checks positive focal lengths, positive size, finite values.
  Status validate() const;
};

// Axis-aligned image box in pixels, (x_min, y_min) top-left.
struct ImageBox {
  double x_min = 0.0;
  double y_min = 0.0;
  double x_max = 0.0;
  double y_max = 0.0;

  double width() const { return x_max - x_min; }
  double height() const { return y_max - y_min; }
  Eigen::Vector2d center() const { return {0.5 * (x_min + x_max), 0.5 * (y_min + y_max)}; }
  bool contains(const ImageBox& other) const {
    return other.x_min >= x_min && other.y_min >= y_min && other.x_max <= x_max &&
           other.y_max <= y_max;
  }
  Eigen::Vector4d as_vector() const { return {x_min, y_min, x_max, y_max}; }
};

// The image shrunk by a margin on each side (the authors: 120 px / 90 px on 640x480, giving
// (120, 90, 520, 390)). Throws std::invalid_argument when the margins leave no box.
ImageBox fov_box(const PinholeCamera& camera, double margin_x_px, double margin_y_px);

}  // namespace opo
