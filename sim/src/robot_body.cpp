#include "opo/sim/robot_body.h"

#include <cmath>

namespace opo {

TriangleMesh sphere_mesh(const Eigen::Vector3f& c, float r, int slices, int stacks) {
  TriangleMesh m;
  for (int i = 0; i <= stacks; ++i) {
    const float el = static_cast<float>(M_PI) * (float(i) / stacks - 0.5f);
    for (int j = 0; j < slices; ++j) {
      const float az = 2.0f * static_cast<float>(M_PI) * j / slices;
      m.vertices.push_back(c + r * Eigen::Vector3f(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)));
    }
  }
  for (int i = 0; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const int a = i * slices + j, b = i * slices + (j + 1) % slices, c2 = a + slices, d = b + slices;
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(a, d, c2);
    }
  return m;
}

TriangleMesh robot_body_mesh(const Kinematics& kin, const RobotConfig& config) {
  const KinematicState s = kin.compute(config);
  const std::vector<bool> fixed = spheres_fixed_in_camera(kin);
  TriangleMesh body;
  for (std::size_t k = 0; k < s.sphere_centers_world.size(); ++k) {
    if (fixed[k]) continue;  // the wrist centre around the camera itself: not a visible link
    body.append(sphere_mesh(s.sphere_centers_world[k].cast<float>(), static_cast<float>(kin.robot().spheres[k].radius_m)));
  }
  return body;
}

}  // namespace opo
