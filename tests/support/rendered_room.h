// Shared test helper: a simulator scene rendered through the Kinect's sensor model, for tests
// that need real-looking frames with known poses (tracking, recordings).
#pragma once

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

}  // namespace opo::test
