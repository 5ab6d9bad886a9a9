// opo fk: forward kinematics of the robot at one configuration, as JSON on stdout.
#include <memory>
#include <ostream>
#include <sstream>

#include "commands.h"
#include "opo/core/io.h"
#include "opo/core/json.h"
#include "opo/core/log.h"
#include "opo/robot/kinematics.h"

namespace opo::apps {
namespace {

struct FkOptions {
  std::string robot;  // empty: the data folder's robot/config/wam_diffdrive.yaml
  std::string base = "0 0 0";
  std::string joints = "0 0 0 0 0 0 0";
  std::string out_file;
  std::string format = "json";
};

int run_fk(const FkOptions& o, std::ostream& out, std::ostream& err) {
  auto base = parse_number_list(o.base, "--base (x y yaw)", 3);
  if (!base) return report_error(err, "fk", base.status());
  auto joints = parse_number_list(o.joints, "--joints (q1 ... q7)", kNumJoints);
  if (!joints) return report_error(err, "fk", joints.status());
  auto robot = load_robot_yaml(o.robot.empty() ? default_robot_yaml() : o.robot);
  if (!robot) return report_error(err, "fk", robot.status());

  RobotConfig c;
  for (int i = 0; i < 3; ++i) c[i] = (*base)[i];
  for (int k = 0; k < kNumJoints; ++k) c[3 + k] = (*joints)[k];
  for (int k = 0; k < kNumJoints; ++k) {
    const auto& l = robot->arm.joint_limits[k];
    if (c[3 + k] < l.lower_rad || c[3 + k] > l.upper_rad) {
      log::warn(log::cat("joint q", k + 1, " = ", c[3 + k], " is outside its limit [", l.lower_rad,
                         ", ", l.upper_rad, "]"));
    }
  }
  const Kinematics kin(*robot);
  const KinematicState s = kin.compute(c);

  if (o.format == "pose") {  // one line "tx ty tz qx qy qz qw", the --camera format of opo project
    const Eigen::Quaterniond q(s.T_world_camera.linear());
    const Eigen::Vector3d t = s.T_world_camera.translation();
    std::ostringstream line;
    line.precision(17);
    line << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " " << q.y() << " " << q.z()
         << " " << q.w() << "\n";
    if (!o.out_file.empty()) {
      if (Status st = write_file_atomic(o.out_file, line.str()); !st) return report_error(err, "fk", st);
    } else {
      out << line.str();
    }
    return 0;
  }
  json::Json j;
  j["robot"] = robot->name;
  j["config"] = {{"base", {c[0], c[1], c[2]}}, {"joints", json::from_vector(c.tail<kNumJoints>())}};
  j["T_world_camera"] = json::from_pose(s.T_world_camera);
  j["frames"] = json::Json::array();
  for (int f = 0; f <= kNumJoints; ++f) j["frames"].push_back(json::from_pose(s.frame(f)));
  j["spheres"] = json::Json::array();
  for (std::size_t i = 0; i < robot->spheres.size(); ++i) {
    const auto& sp = robot->spheres[i];
    json::Json e;
    if (sp.frame > 0) e["frame"] = sp.frame;
    else e["frame"] = frame_name(sp.frame);
    e["center"] = json::from_vector(s.sphere_centers_world[i]);
    e["radius"] = sp.radius_m;
    j["spheres"].push_back(e);
  }
  const std::string text = json::dump(j);
  if (!o.out_file.empty()) {
    if (Status st = write_file_atomic(o.out_file, text); !st) return report_error(err, "fk", st);
    log::info("wrote " + o.out_file);
  } else {
    out << text;
  }
  return 0;
}

}  // namespace

Command make_fk_command() {
  auto o = std::make_shared<FkOptions>();
  Command c;
  c.setup = [o](CLI::App& app) {
    CLI::App* sub = app.add_subcommand(
        "fk", "Forward kinematics: camera pose, every frame and every avoidance sphere (world "
              "frame) as JSON");
    sub->add_option("--robot", o->robot, "robot YAML (default: wam_diffdrive.yaml of the data folder, see --data-dir)");
    sub->add_option("--base", o->base, "chassis pose \"x y yaw\" (m, m, rad)")
        ->capture_default_str();
    sub->add_option("--joints", o->joints, "arm joints \"q1 ... q7\" (rad)")->capture_default_str();
    sub->add_option("--out", o->out_file, "write the output to this file instead of stdout");
    sub->add_option("--format", o->format,
                    "json: camera, frames and spheres; pose: the camera pose as one line "
                    "\"tx ty tz qx qy qz qw\" (the --camera format of opo project)")
        ->check(CLI::IsMember({"json", "pose"}))
        ->capture_default_str();
    return sub;
  };
  c.run = [o](std::ostream& out, std::ostream& err) { return run_fk(*o, out, err); };
  return c;
}

}  // namespace opo::apps
