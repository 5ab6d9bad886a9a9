// Shared test helper: a simulator scene rendered through the Kinect's sensor model, for tests
// that need real-looking frames with known poses (tracking, recordings).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "opo/sim/renderer.h"
#include "opo/sim/scene.h"
#include "opo/sim/sensor.h"
#include "support/test_camera.h"

namespace opo::test {

inline Scene scene_file(const std::string& path) {
  auto s = load_scene(path);
  if (!s) throw std::runtime_error(s.status().message());
  return *s;
}

struct Room {
  Scene scene;
  Renderer renderer;
  explicit Room(const std::string& path = std::string(OPO_DATASETS_DIR) + "/scenes/bedroom.yaml")
      : Room(scene_file(path)) {}
  explicit Room(Scene s) : scene(std::move(s)) {
    renderer.add_mesh(scene.room_mesh(), 0);
    for (std::size_t k = 0; k < scene.objects.size(); ++k)
      renderer.add_mesh(scene.objects[k].mesh_world, static_cast<std::uint16_t>(k + 1));
    renderer.commit();
  }
  // The frame at T, stamped t: the Kinect's noise model (or none), the camera's twist blurring it.
  RgbdFrame frame(const Eigen::Isometry3d& T, double t, bool noisy, int seed = 0,
                  const CameraTwist& twist = CameraTwist{}) const {
    SensorModelConfig c;
    if (!noisy) {
      c.noise_coeff_per_m = 0.0;
      c.dropout_cos = 0.0;
    }
    RgbdFrame f = apply_sensor_model(renderer.render(kinect(), T), kinect(), twist, c, seed, t);
    f.timestamp_s = t;
    return f;
  }
};

// The simulator's look-around in `room`: the chassis turning in place at the scene's start at w
// rad/s, the camera 0.3 m off its centre and 1.1 m up, at yaw; the camera pose and its twist.
inline std::pair<Eigen::Isometry3d, CameraTwist> turning_camera(const Room& room, double yaw, double w) {
  const Eigen::Vector2d c0 = room.scene.start.head<2>();
  const Eigen::Vector3d eye(c0.x() + 0.3 * std::cos(yaw), c0.y() + 0.3 * std::sin(yaw), 1.1);
  const Eigen::Isometry3d T = look_at(eye, eye + Eigen::Vector3d(std::cos(yaw), std::sin(yaw), -0.3));
  CameraTwist tw;
  tw.angular_radps = T.linear().transpose() * Eigen::Vector3d(0, 0, w);
  tw.linear_mps = T.linear().transpose() * Eigen::Vector3d(-0.3 * w * std::sin(yaw), 0.3 * w * std::cos(yaw), 0);
  return {T, tw};
}

}  // namespace opo::test
