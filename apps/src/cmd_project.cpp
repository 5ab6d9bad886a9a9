// opo project: image box of an ellipsoid seen by a pinhole camera (paper eq. 17/18).
#include <memory>
#include <ostream>

#include "commands.h"
#include "opo/core/ellipsoid.h"
#include "opo/core/geometry.h"
#include "opo/core/io.h"
#include "opo/core/json.h"

namespace opo::apps {
namespace {

struct ProjectOptions {
  std::string intrinsics;
  std::string camera;
  std::string ellipsoid;
};

int run_project(const ProjectOptions& o, std::ostream& out, std::ostream& err) {
  auto k = parse_number_list(o.intrinsics, "--intrinsics (fx fy cx cy)", 4);
  if (!k) return report_error(err, "project", k.status());
  PinholeCamera cam{(*k)[0], (*k)[1], (*k)[2], (*k)[3], 640, 480};
  if (Status s = cam.validate(); !s) {
    return report_error(err, "project", Status::invalid_argument("--intrinsics: " + s.message()));
  }
  auto c = parse_number_list(o.camera, "--camera (tx ty tz qx qy qz qw)", 7);
  if (!c) return report_error(err, "project", c.status());
  auto qc = quaternion_from_xyzw((*c)[3], (*c)[4], (*c)[5], (*c)[6]);
  if (!qc) {
    return report_error(err, "project",
                        Status::invalid_argument("--camera: " + qc.status().message()));
  }
  auto e = parse_number_list(o.ellipsoid, "--ellipsoid (x y z qx qy qz qw a b c)", 10);
  if (!e) return report_error(err, "project", e.status());
  auto qe = quaternion_from_xyzw((*e)[3], (*e)[4], (*e)[5], (*e)[6]);
  if (!qe) {
    return report_error(err, "project",
                        Status::invalid_argument("--ellipsoid: " + qe.status().message()));
  }
  Ellipsoid ell;
  ell.center = {(*e)[0], (*e)[1], (*e)[2]};
  ell.rotation = qe->toRotationMatrix();
  ell.radii = {(*e)[7], (*e)[8], (*e)[9]};
  if (!(ell.radii.minCoeff() > 0.0)) {
    return report_error(err, "project",
                        Status::invalid_argument("--ellipsoid: radii a b c must be positive, got " +
                                                 format_double(ell.radii[0]) + " " +
                                                 format_double(ell.radii[1]) + " " +
                                                 format_double(ell.radii[2])));
  }
  const Eigen::Isometry3d T_world_camera =
      make_pose(Eigen::Vector3d((*c)[0], (*c)[1], (*c)[2]), *qc);
  const ProjectedBox pb = project_ellipsoid(ell, cam, T_world_camera);
  json::Json j;
  j["status"] = projection_status_name(pb.status);
  if (pb.ok()) j["bbox"] = {pb.box.x_min, pb.box.y_min, pb.box.x_max, pb.box.y_max};
  out << j.dump() << "\n";
  return 0;
}

}  // namespace

Command make_project_command() {
  auto o = std::make_shared<ProjectOptions>();
  Command c;
  c.setup = [o](CLI::App& app) {
    CLI::App* sub = app.add_subcommand(
        "project", "Image bounding box of an ellipsoid (dual-quadric projection) as JSON");
    sub->add_option("--intrinsics", o->intrinsics, "\"fx fy cx cy\" (pixels)")->required();
    sub->add_option("--camera", o->camera,
                    "T_world_camera \"tx ty tz qx qy qz qw\" (optical frame: x right, y down, "
                    "z forward)")
        ->required();
    sub->add_option("--ellipsoid", o->ellipsoid,
                    "\"x y z qx qy qz qw a b c\": centre, orientation, semi-axes (m)")
        ->required();
    return sub;
  };
  c.run = [o](std::ostream& out, std::ostream& err) { return run_project(*o, out, err); };
  return c;
}

}  // namespace opo::apps
