// The robot's own body as render geometry: a sphere mesh at every avoidance sphere (they cover
// the links), so a pose that looks at the robot really puts it into the image.
#pragma once

#include <cstdint>

#include "opo/robot/kinematics.h"
#include "opo/sim/mesh.h"

namespace opo {

// Instance id of robot pixels in rendered label images (instance masks never use it).
constexpr std::uint16_t kRobotLabel = 65535;

TriangleMesh sphere_mesh(const Eigen::Vector3f& center, float radius, int slices = 12, int stacks = 8);
TriangleMesh robot_body_mesh(const Kinematics& kin, const RobotConfig& config);

}  // namespace opo
