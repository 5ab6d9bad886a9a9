// Kinect-like sensor model applied to a rendered frame: axial depth noise growing with depth
// squared, a valid range, dropout at grazing angles, motion blur from each pixel's image motion
// during the exposure, flat-shaded colour, and instance masks of objects only (never the robot).
// Deterministic for a given seed and frame index.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "opo/core/camera.h"
#include "opo/core/status.h"
#include "opo/perception/rgbd.h"
#include "opo/sim/renderer.h"

namespace opo {

struct SensorModelConfig {
  double min_range_m = 0.5;
  double max_range_m = 8.0;
  // sigma_z = noise_coeff * z^2 (Khoshelham & Elberink 2012 measured about 1.4e-3 per m for
  // the Kinect v1 at 1-5 m).
  double noise_coeff_per_m = 1.4e-3;
  // Grazing angles: no return when |cos(incidence)| < dropout_cos; between dropout_cos and
  // 2 * dropout_cos a pixel drops out with linearly falling probability.
  double dropout_cos = 0.12;
  // Motion blur: image motion (px) of each pixel during the exposure; above blur_invalid_px the
  // pixel is invalid, above blur_noisy_px its depth noise grows with the motion.
  double exposure_s = 0.015;
  double blur_noisy_px = 1.5;
  double blur_invalid_px = 6.0;
  // Detector stand-in: an instance whose mask touches the image border (truncated by the field
  // of view) is reported in RgbdFrame::truncated_ids; mapping counts it as a sighting but does
  // not model the object from it, as object SLAM front ends discard truncated detections (their
  // boxes do not bound the object).
  bool report_truncated = true;
  int truncation_border_px = 2;
  std::uint64_t seed = 1;
  Status validate() const;  // YAML: sim_robot.h
};

// Camera velocity expressed in the camera frame at the frame's instant.
struct CameraTwist {
  Eigen::Vector3d linear_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_radps = Eigen::Vector3d::Zero();
};

struct SensorStats {
  int valid = 0, out_of_range = 0, grazing = 0, blurred_invalid = 0, blurred_noisy = 0;
  int robot_pixels = 0;  // rendered robot pixels (before any dropout)
  int truncated_instances = 0;  // instances whose mask touches the border
  double max_image_motion_px = 0.0;
};

// Image motion (px) of a point at camera-frame position p over `exposure_s` for the twist.
double pixel_motion_px(const PinholeCamera& K, const Eigen::Vector3d& p_camera, const CameraTwist& twist,
                       double exposure_s);

RgbdFrame apply_sensor_model(const RenderOutput& render, const PinholeCamera& K, const CameraTwist& twist,
                             const SensorModelConfig& config, std::uint64_t frame_index, double timestamp_s,
                             SensorStats* stats = nullptr);

// The robot's self-filter: clears the depth (and mask) of the pixels showing the robot's own body
// in `render` (label kRobotLabel), grown by `padding_px` pixels in each direction. Returns the
// number of depth pixels cleared.
int remove_robot_pixels(const RenderOutput& render, int padding_px, RgbdFrame* frame);

}  // namespace opo
