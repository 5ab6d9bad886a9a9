#include <algorithm>
#include <cmath>
#include <sstream>

#include "opo/core/geometry.h"
#include "opo/core/io.h"
#include "opo/core/yaml.h"
#include "opo/robot/robot_model.h"

namespace opo {

double CameraModel::linear_speed_limit_mps(double target_distance_m) const {
  if (!(max_target_image_speed_pxps > 0.0)) return max_linear_speed_mps;
  const double d = std::max(target_distance_m, kMinTargetDistanceM);
  return std::min(max_linear_speed_mps, max_target_image_speed_pxps * d / intrinsics.fx);
}

std::string frame_name(int frame) {
  if (frame == kChassisFrame) return "chassis";
  if (frame == kArmBaseFrame) return "arm_base";
  return std::to_string(frame);
}

bool RobotModel::within_joint_limits(const JointVector& q, double tol) const {
  for (int k = 0; k < kNumJoints; ++k) {
    if (q[k] < arm.joint_limits[k].lower_rad - tol || q[k] > arm.joint_limits[k].upper_rad + tol) {
      return false;
    }
  }
  return true;
}

Status RobotModel::validate() const {
  std::ostringstream os;
  auto fail = [&]() { return Status::invalid_argument(os.str()); };
  if (chassis.type != "diff_drive") {
    os << "chassis.type: only 'diff_drive' is supported, got '" << chassis.type << "'";
    return fail();
  }
  if (!(chassis.max_linear_speed_mps > 0.0) || !(chassis.max_angular_speed_radps > 0.0)) {
    os << "chassis speed limits must be positive";
    return fail();
  }
  if (!(chassis.footprint_radius_m > 0.0)) {
    os << "chassis.footprint_radius_m must be positive";
    return fail();
  }
  for (int k = 0; k < kNumJoints; ++k) {
    const auto& l = arm.joint_limits[k];
    if (!(l.lower_rad < l.upper_rad)) {
      os << "arm.joint_limits_rad[" << k << "]: lower " << l.lower_rad << " must be below upper "
         << l.upper_rad;
      return fail();
    }
    if (!(arm.max_joint_speed_radps[k] > 0.0)) {
      os << "arm.max_joint_speed_radps[" << k << "] must be positive, got "
         << arm.max_joint_speed_radps[k];
      return fail();
    }
  }
  if (Status s = camera.intrinsics.validate(); !s) return Status::invalid_argument("camera.intrinsics: " + s.message());
  if (!(camera.fov_margin_x_px >= 0.0 && camera.fov_margin_y_px >= 0.0 &&
        2.0 * camera.fov_margin_x_px < camera.intrinsics.width &&
        2.0 * camera.fov_margin_y_px < camera.intrinsics.height)) {
    os << "camera.fov_margin_px: margins (" << camera.fov_margin_x_px << ", "
       << camera.fov_margin_y_px << ") leave no FOV box in a " << camera.intrinsics.width << "x"
       << camera.intrinsics.height << " image";
    return fail();
  }
  if (!(camera.max_linear_speed_mps > 0.0) || !(camera.max_angular_speed_radps > 0.0)) {
    os << "camera speed limits must be positive";
    return fail();
  }
  if (!(camera.max_target_image_speed_pxps >= 0.0) || !std::isfinite(camera.max_target_image_speed_pxps)) {
    os << "camera.max_target_image_speed_pxps must be >= 0 (0 = off), got " << camera.max_target_image_speed_pxps;
    return fail();
  }
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    if (!(spheres[i].radius_m > 0.0)) {
      os << "spheres[" << i << "].radius must be positive, got " << spheres[i].radius_m;
      return fail();
    }
    if (spheres[i].frame < kChassisFrame || spheres[i].frame > kNumJoints) {
      os << "spheres[" << i << "].frame " << spheres[i].frame << " is not a robot frame";
      return fail();
    }
  }
  return Status::ok();
}

namespace {

using yaml::Reader;

// {xyz: [3], rpy: [3]} or {xyz: [3], rotation: [[3],[3],[3]]}
Eigen::Isometry3d read_transform(const Reader& r) {
  r.expect_map({"xyz", "rpy", "rotation"});
  const Eigen::Vector3d t = r.child("xyz").as_vector3();
  const bool has_rpy = r.has("rpy"), has_rot = r.has("rotation");
  if (has_rpy == has_rot) r.fail("give exactly one of 'rpy' or 'rotation'");
  Eigen::Matrix3d R;
  if (has_rpy) {
    const Eigen::Vector3d rpy = r.child("rpy").as_vector3();
    R = rotation_from_rpy(rpy[0], rpy[1], rpy[2]);
  } else {
    const Reader rot = r.child("rotation");
    rot.expect_sequence();
    if (rot.size() != 3) rot.fail("expected 3 rows of 3 numbers");
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d row = rot.at(i).as_vector3();
      R.row(i) = row.transpose();
    }
    if (!is_rotation(R, 1e-3)) rot.fail("not a rotation matrix (rows must be orthonormal, det +1)");
    R = orthonormalize(R);
  }
  return make_pose(t, R);
}

int read_frame(const Reader& r) {
  const std::string s = r.as_string();
  if (s == "chassis") return kChassisFrame;
  if (s == "arm_base") return kArmBaseFrame;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0' || v < 1 || v > kNumJoints) {
    r.fail("expected 'chassis', 'arm_base' or a DH frame 1.." + std::to_string(kNumJoints) +
           ", got '" + s + "'");
  }
  return static_cast<int>(v);
}

RobotModel read_robot(const Reader& root) {
  root.expect_map({"name", "chassis", "arm", "camera", "spheres"});
  RobotModel m;
  m.name = root.get_string("name");

  const Reader ch = root.child("chassis");
  ch.expect_map({"type", "T_base_arm", "max_linear_speed_mps", "max_angular_speed_radps",
                 "footprint_radius_m"});
  m.chassis.type = ch.get_string("type");
  if (m.chassis.type != "diff_drive") ch.child("type").fail("only 'diff_drive' is supported");
  m.chassis.T_base_arm = read_transform(ch.child("T_base_arm"));
  m.chassis.max_linear_speed_mps = ch.get_double("max_linear_speed_mps");
  m.chassis.max_angular_speed_radps = ch.get_double("max_angular_speed_radps");
  m.chassis.footprint_radius_m = ch.get_double("footprint_radius_m", m.chassis.footprint_radius_m);
  // Reported with the file, line and key (RobotModel::validate checks the same without them).
  auto positive = [](const Reader& r, const char* key, double value) {
    if (!(value > 0.0) || !std::isfinite(value)) r.child(key).fail("must be a positive number");
  };
  positive(ch, "max_linear_speed_mps", m.chassis.max_linear_speed_mps);
  positive(ch, "max_angular_speed_radps", m.chassis.max_angular_speed_radps);
  if (ch.has("footprint_radius_m")) positive(ch, "footprint_radius_m", m.chassis.footprint_radius_m);

  const Reader arm = root.child("arm");
  arm.expect_map({"dh", "joint_limits_rad", "max_joint_speed_radps"});
  const Reader dh = arm.child("dh");
  const Reader lim = arm.child("joint_limits_rad");
  const Reader spd = arm.child("max_joint_speed_radps");
  dh.expect_sequence();
  lim.expect_sequence();
  spd.expect_sequence();
  if (dh.size() != lim.size() || dh.size() != spd.size()) {
    std::ostringstream os;
    os << "arm.dh has " << dh.size() << " rows but joint_limits_rad has " << lim.size()
       << " and max_joint_speed_radps has " << spd.size() << "; all three need one entry per joint";
    arm.fail(os.str());
  }
  if (dh.size() != static_cast<std::size_t>(kNumJoints)) {
    dh.fail("expected " + std::to_string(kNumJoints) + " DH rows (opo's configuration is x, y, "
            "yaw + " + std::to_string(kNumJoints) + " joints), got " + std::to_string(dh.size()));
  }
  for (int k = 0; k < kNumJoints; ++k) {
    const Reader row = dh.at(k);
    row.expect_map({"a", "alpha", "d", "theta_offset"});
    m.arm.dh[k] = {row.get_double("a"), row.get_double("alpha"), row.get_double("d"),
                   row.get_double("theta_offset", 0.0)};
    const auto l = lim.at(k).as_doubles(2);
    if (!(l[0] < l[1])) lim.at(k).fail("lower limit must be below the upper limit");
    m.arm.joint_limits[k] = {l[0], l[1]};
    m.arm.max_joint_speed_radps[k] = spd.at(k).as_double();
    if (!(m.arm.max_joint_speed_radps[k] > 0.0)) spd.at(k).fail("speed limit must be positive");
  }

  const Reader cam = root.child("camera");
  cam.expect_map({"T_ee_camera", "intrinsics", "fov_margin_px", "max_linear_speed_mps",
                  "max_angular_speed_radps", "max_target_image_speed_pxps"});
  m.camera.T_ee_camera = read_transform(cam.child("T_ee_camera"));
  const Reader in = cam.child("intrinsics");
  in.expect_map({"fx", "fy", "cx", "cy", "width", "height"});
  m.camera.intrinsics = {in.get_double("fx"), in.get_double("fy"), in.get_double("cx"),
                         in.get_double("cy"),  in.child("width").as_int(),
                         in.child("height").as_int()};
  if (Status s = m.camera.intrinsics.validate(); !s) in.fail(s.message());
  if (cam.has("fov_margin_px")) {
    const auto mg = cam.child("fov_margin_px").as_doubles(2);
    m.camera.fov_margin_x_px = mg[0];
    m.camera.fov_margin_y_px = mg[1];
  }
  m.camera.max_linear_speed_mps = cam.get_double("max_linear_speed_mps", 0.5);
  m.camera.max_angular_speed_radps = cam.get_double("max_angular_speed_radps", 0.5);
  m.camera.max_target_image_speed_pxps = cam.get_double("max_target_image_speed_pxps", 0.0);
  if (cam.has("max_linear_speed_mps")) positive(cam, "max_linear_speed_mps", m.camera.max_linear_speed_mps);
  if (cam.has("max_angular_speed_radps")) positive(cam, "max_angular_speed_radps", m.camera.max_angular_speed_radps);
  if (cam.has("max_target_image_speed_pxps") &&
      (!(m.camera.max_target_image_speed_pxps >= 0.0) || !std::isfinite(m.camera.max_target_image_speed_pxps)))
    cam.child("max_target_image_speed_pxps").fail("must be a number >= 0 (0 = off)");

  if (root.has("spheres")) {
    const Reader sp = root.child("spheres");
    sp.expect_sequence();
    for (std::size_t i = 0; i < sp.size(); ++i) {
      const Reader s = sp.at(i);
      s.expect_map({"frame", "center", "radius"});
      AvoidanceSphere a;
      a.frame = read_frame(s.child("frame"));
      a.center = s.child("center").as_vector3();
      a.radius_m = s.get_double("radius");
      if (!(a.radius_m > 0.0)) s.child("radius").fail("radius must be positive");
      m.spheres.push_back(a);
    }
  }
  return m;
}

}  // namespace

Result<RobotModel> parse_robot_yaml(const std::string& text, const std::string& source) {
  try {
    RobotModel m = read_robot(Reader::parse(text, source));
    if (Status s = m.validate(); !s) return Status::invalid_argument(source + ": " + s.message());
    return m;
  } catch (const yaml::ConfigError& e) {
    return Status::parse_error(e.what());
  } catch (const YAML::Exception& e) {
    return Status::parse_error(source + ": " + e.what());
  }
}

Result<RobotModel> load_robot_yaml(const std::string& path) {
  auto text = read_text_file(path);
  if (!text) return Status(text.status().code(), "robot file: " + text.status().message());
  return parse_robot_yaml(*text, path);
}

std::string robot_to_yaml(const RobotModel& m) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  auto transform = [&](const Eigen::Isometry3d& T) {
    e << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "xyz" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) e << T.translation()[i];
    e << YAML::EndSeq << YAML::Key << "rotation" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int r = 0; r < 3; ++r) {
      e << YAML::Flow << YAML::BeginSeq;
      for (int c = 0; c < 3; ++c) e << T.linear()(r, c);
      e << YAML::EndSeq;
    }
    e << YAML::EndSeq << YAML::EndMap;
  };
  e << YAML::BeginMap << YAML::Key << "name" << YAML::Value << m.name;
  e << YAML::Key << "chassis" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "type" << YAML::Value << m.chassis.type;
  e << YAML::Key << "T_base_arm" << YAML::Value;
  transform(m.chassis.T_base_arm);
  e << YAML::Key << "max_linear_speed_mps" << YAML::Value << m.chassis.max_linear_speed_mps;
  e << YAML::Key << "max_angular_speed_radps" << YAML::Value << m.chassis.max_angular_speed_radps;
  e << YAML::Key << "footprint_radius_m" << YAML::Value << m.chassis.footprint_radius_m;
  e << YAML::EndMap;
  e << YAML::Key << "arm" << YAML::Value << YAML::BeginMap << YAML::Key << "dh" << YAML::Value
    << YAML::BeginSeq;
  for (const auto& r : m.arm.dh) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "a" << YAML::Value << r.a_m << YAML::Key
      << "alpha" << YAML::Value << r.alpha_rad << YAML::Key << "d" << YAML::Value << r.d_m
      << YAML::Key << "theta_offset" << YAML::Value << r.theta_offset_rad << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::Key << "joint_limits_rad" << YAML::Value << YAML::BeginSeq;
  for (const auto& l : m.arm.joint_limits) {
    e << YAML::Flow << YAML::BeginSeq << l.lower_rad << l.upper_rad << YAML::EndSeq;
  }
  e << YAML::EndSeq << YAML::Key << "max_joint_speed_radps" << YAML::Value << YAML::Flow
    << YAML::BeginSeq;
  for (double s : m.arm.max_joint_speed_radps) e << s;
  e << YAML::EndSeq << YAML::EndMap;
  const auto& c = m.camera;
  e << YAML::Key << "camera" << YAML::Value << YAML::BeginMap << YAML::Key << "T_ee_camera"
    << YAML::Value;
  transform(c.T_ee_camera);
  e << YAML::Key << "intrinsics" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
    << "fx" << YAML::Value << c.intrinsics.fx << YAML::Key << "fy" << YAML::Value
    << c.intrinsics.fy << YAML::Key << "cx" << YAML::Value << c.intrinsics.cx << YAML::Key << "cy"
    << YAML::Value << c.intrinsics.cy << YAML::Key << "width" << YAML::Value << c.intrinsics.width
    << YAML::Key << "height" << YAML::Value << c.intrinsics.height << YAML::EndMap;
  e << YAML::Key << "fov_margin_px" << YAML::Value << YAML::Flow << YAML::BeginSeq
    << c.fov_margin_x_px << c.fov_margin_y_px << YAML::EndSeq;
  e << YAML::Key << "max_linear_speed_mps" << YAML::Value << c.max_linear_speed_mps;
  e << YAML::Key << "max_angular_speed_radps" << YAML::Value << c.max_angular_speed_radps;
  e << YAML::Key << "max_target_image_speed_pxps" << YAML::Value << c.max_target_image_speed_pxps;
  e << YAML::EndMap << YAML::Key << "spheres" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : m.spheres) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "frame" << YAML::Value
      << frame_name(s.frame) << YAML::Key << "center" << YAML::Value << YAML::Flow
      << YAML::BeginSeq << s.center.x() << s.center.y() << s.center.z() << YAML::EndSeq
      << YAML::Key << "radius" << YAML::Value << s.radius_m << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace opo
