// FCL adapter: the only file that includes FCL. Double instantiations only (float ones compile
// for a minute per file). Debian's FCL 0.7 crashes in fcl::distance with Plane/Halfspace, so
// this uses fcl::collide with contacts, which reports the penetration depth.
#include <fcl/narrowphase/collision.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/geometry/shape/sphere.h>

#include <memory>

#include "opo/planning/factors.h"

namespace opo {

double fcl_sphere_halfspace_penetration(const Eigen::Vector3d& center, double radius,
                                        const Eigen::Vector3d& normal, double offset) {
  // FCL's halfspace is the solid {x : n·x <= d}; the in-view side n·x + offset > 0 is
  // {x : (-n)·x < offset}.
  auto sphere = std::make_shared<fcl::Sphered>(radius);
  auto half = std::make_shared<fcl::Halfspaced>(-normal, offset);
  fcl::Transform3d ts = fcl::Transform3d::Identity();
  ts.translation() = center;
  fcl::CollisionObjectd a(sphere, ts), b(half, fcl::Transform3d::Identity());
  fcl::CollisionRequestd req(1, true);
  fcl::CollisionResultd res;
  fcl::collide(&a, &b, req, res);
  if (!res.isCollision() || res.numContacts() == 0) return -1.0;
  return res.getContact(0).penetration_depth;
}

}  // namespace opo
