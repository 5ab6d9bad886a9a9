#include "opo/sim/scene_generator.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <sstream>
#include <vector>


#include "opo/core/config_fields.h"
#include "opo/core/geometry.h"
#include "opo/core/io.h"
#include "opo/sim/mesh.h"
#include "opo/sim/scene.h"
#include "opo/sim/scene_check.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

struct Piece {
  std::string label, mesh;  // mesh relative to the datasets folder, or absolute
  double scale_min = 0.0, scale_max = 0.0;  // a user's mesh: its scale range (0: the jitter)
};
const std::map<std::string, Piece>& pieces() {
  static const std::map<std::string, Piece> p = {
      {"bed", {"bed", "meshes/aws_Bed_01/aws_Bed_01_visual.DAE"}},
      {"sofa", {"sofa", "meshes/aws_SofaC_01/aws_SofaC_01_visual.DAE"}},
      {"chair", {"chair", "meshes/aws_ChairA_01/aws_ChairA_01_visual.DAE"}},
      {"armchair", {"chair", "meshes/aws_ChairD_01/aws_ChairD_01_visual.DAE"}},
      {"coffee_table", {"table", "meshes/aws_CoffeeTable_01/aws_CoffeeTable_01_visual.DAE"}},
      {"table", {"table", "meshes/aws_KitchenTable_01/aws_KitchenTable_01_visual.DAE"}},
      {"nightstand", {"nightstand", "meshes/aws_NightStand_01/aws_NightStand_01_visual.DAE"}},
      {"desk", {"desk", "meshes/aws_ReadingDesk_01/aws_ReadingDesk_01_visual.DAE"}},
  };
  return p;
}

// A mesh's box in its own frame: the extents and the box centre's offset from the origin.
struct Footprint {
  Eigen::Vector3d extent, offset;
};

struct Placed {
  std::string piece;
  Eigen::Vector2d centre;  // of the box, world
  double yaw = 0.0, scale = 1.0;
};

class Generator {
 public:
  Generator(std::uint64_t seed, const SceneGeneratorConfig& cfg, std::string datasets, std::string robot)
      : rng_(seed), cfg_(cfg), datasets_(std::move(datasets)), robot_(std::move(robot)), seed_(seed) {}

  Result<std::string> run() {
    pieces_ = pieces();
    for (std::size_t k = 0; k < cfg_.meshes.size(); ++k) {
      const GeneratorMesh& m = cfg_.meshes[k];
      const std::string name = "user_" + std::to_string(k + 1);
      pieces_[name] = {m.label, fs::absolute(m.mesh).string(), m.scale_min, m.scale_max};
      user_pieces_.push_back(name);
    }
    for (const auto& [name, p] : pieces_) {
      auto mesh = load_mesh((fs::path(datasets_) / p.mesh).string());
      if (!mesh) return Status(mesh.status().code(), "generator mesh '" + p.mesh + "': " + mesh.status().message());
      const GravityBox b = mesh_box(*mesh, Eigen::Vector3d::Zero(), 0.0);
      footprints_[name] = {b.extent, b.center};
    }
    for (int attempt = 0; attempt < cfg_.max_attempts; ++attempt) {
      const std::string yaml = draw();
      auto scene = parse_scene(yaml, "generated:" + std::to_string(seed_), datasets_);
      if (scene && check_scene(*scene)) return yaml;
    }
    return Status::infeasible("no valid scene for seed " + std::to_string(seed_) + " in " +
                              std::to_string(cfg_.max_attempts) + " draws");
  }

 private:
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  int integer(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng_); }

  // The room outline, counter-clockwise, rotated by a random yaw about its centre at the origin.
  std::vector<Eigen::Vector2d> room() {
    const double w = uniform(cfg_.min_side_m, cfg_.max_side_m), h = uniform(cfg_.min_side_m, cfg_.max_side_m);
    std::vector<Eigen::Vector2d> p = {{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2}, {-w / 2, h / 2}};
    if (uniform(0, 1) < cfg_.l_shape_probability) {  // cut the +x +y corner
      const double cx = w * uniform(0.3, 0.5), cy = h * uniform(0.3, 0.5);
      p = {{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2 - cy}, {w / 2 - cx, h / 2 - cy}, {w / 2 - cx, h / 2}, {-w / 2, h / 2}};
    }
    const Eigen::Rotation2Dd R(uniform(0, 2 * kPi));
    for (Eigen::Vector2d& v : p) v = R * v;
    return p;
  }

  // One cluster's pieces in its own frame (x along the cluster's main piece).
  std::vector<Placed> cluster(const std::string& id) {
    std::vector<Placed> out;
    const int kind = integer(0, 3);
    auto ext = [&](const std::string& piece) { return footprints_[piece].extent; };
    if (kind == 0) {  // a single piece
      static const char* singles[] = {"bed", "sofa", "coffee_table", "nightstand", "armchair", "table"};
      const int pick = integer(0, 5 + static_cast<int>(user_pieces_.size()));
      out.push_back({pick < 6 ? std::string(singles[pick]) : user_pieces_[static_cast<std::size_t>(pick - 6)], {0, 0}, 0.0, 1.0});
    } else if (kind == 1) {  // a table with 1-4 chairs around it
      out.push_back({"table", {0, 0}, 0.0, 1.0});
      const Eigen::Vector3d t = ext("table"), c = ext("chair");
      const Eigen::Vector2d seats[4] = {{0.5 * (t.x() + c.y()) + 0.15, 0},
                                        {-0.5 * (t.x() + c.y()) - 0.15, 0},
                                        {0, 0.5 * (t.y() + c.y()) + 0.15},
                                        {0, -0.5 * (t.y() + c.y()) - 0.15}};
      const double facing[4] = {kPi, 0, -kPi / 2, kPi / 2};
      const int n = integer(1, 4);
      for (int k = 0; k < n; ++k) out.push_back({"chair", seats[k], facing[k], 1.0});
    } else if (kind == 2) {  // a desk with its chair
      out.push_back({"desk", {0, 0}, 0.0, 1.0});
      const Eigen::Vector3d d = ext("desk"), c = ext("chair");
      out.push_back({"chair", {0.5 * (d.x() + c.x()) + 0.15, 0}, kPi, 1.0});
    } else {  // a pair of nightstands
      const double w = ext("nightstand").y();
      out.push_back({"nightstand", {0, -0.5 * w - 0.3}, 0.0, 1.0});
      out.push_back({"nightstand", {0, 0.5 * w + 0.3}, 0.0, 1.0});
    }
    (void)id;
    return out;
  }

  std::string draw() {
    const std::vector<Eigen::Vector2d> outline = room();
    Eigen::Vector2d lo = outline.front(), hi = outline.front();
    for (const auto& v : outline) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    std::ostringstream os;
    os << "# Generated by opo scene generate --seed " << seed_ << "\nname: generated_" << seed_ << "\nroom: {polygon: [";
    for (std::size_t i = 0; i < outline.size(); ++i)
      os << (i ? ", " : "") << "[" << format_double(outline[i].x()) << ", " << format_double(outline[i].y()) << "]";
    os << "], wall_height_m: 2.5}\nobjects:\n";
    const int n_clusters = integer(cfg_.min_clusters, cfg_.max_clusters);
    int n = 0;
    for (int k = 0; k < n_clusters; ++k) {
      const std::string cid = "cluster_" + std::to_string(k + 1);
      const Eigen::Vector2d c(uniform(lo.x(), hi.x()), uniform(lo.y(), hi.y()));
      const double yaw = uniform(0, 2 * kPi);
      const Eigen::Rotation2Dd R(yaw);
      for (const Placed& p : cluster(cid)) {
        const Footprint& f = footprints_[p.piece];
        const Piece& piece = pieces_.at(p.piece);
        const double scale = piece.scale_max > 0 ? uniform(piece.scale_min, piece.scale_max)
                                                 : 1.0 + uniform(-cfg_.scale_jitter, cfg_.scale_jitter);
        const double object_yaw = wrap_angle(yaw + p.yaw);
        // The box centre at c + R p.centre: the mesh origin is the box centre minus its offset.
        const Eigen::Vector2d centre = c + R * p.centre;
        const Eigen::Vector2d origin = centre - Eigen::Rotation2Dd(object_yaw) * (scale * f.offset.head<2>());
        os << "  - {id: " << p.piece << "_" << ++n << ", label: " << piece.label << ", mesh: \""
           << (fs::path(datasets_) / piece.mesh).string() << "\", xyz: [" << format_double(origin.x())
           << ", " << format_double(origin.y()) << ", 0.0], yaw_rad: " << format_double(object_yaw)
           << ", scale: " << format_double(scale) << ", cluster: " << cid << "}\n";
      }
    }
    const Eigen::Vector2d s(uniform(lo.x(), hi.x()), uniform(lo.y(), hi.y()));
    os << "robot: {config: " << robot_ << ", start: [" << format_double(s.x()) << ", " << format_double(s.y()) << ", "
       << format_double(uniform(-kPi, kPi)) << "], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}\n";
    return os.str();
  }

  std::mt19937_64 rng_;
  SceneGeneratorConfig cfg_;
  std::string datasets_, robot_;
  std::uint64_t seed_;
  std::map<std::string, Footprint> footprints_;
  std::map<std::string, Piece> pieces_;
  std::vector<std::string> user_pieces_;
};

template <class C, class V>
void visit_generator_mesh(C& c, V& v) {
  v("mesh", c.mesh);
  v("label", c.label);
  v("scale_min", c.scale_min, config::in(0.01, 100.0));
  v("scale_max", c.scale_max, config::in(0.01, 100.0));
  v.require(!c.mesh.empty(), "mesh", "names no mesh file");
  v.require(!c.label.empty(), "label", "names no label");
  v.require(c.scale_max >= c.scale_min, "scale_max", "must be at least scale_min");
}

template <class C, class V>
void visit_generator(C& c, V& v) {
  v("min_side_m", c.min_side_m, config::in(3.0, 100.0));
  v("max_side_m", c.max_side_m, config::in(3.0, 100.0));
  v.require(c.max_side_m >= c.min_side_m, "max_side_m", "must be at least min_side_m");
  v("l_shape_probability", c.l_shape_probability, config::in(0.0, 1.0));
  v("min_clusters", c.min_clusters, config::in(1, 20));
  v("max_clusters", c.max_clusters, config::in(1, 20));
  v.require(c.max_clusters >= c.min_clusters, "max_clusters", "must be at least min_clusters");
  v("scale_jitter", c.scale_jitter, config::in(0.0, 0.5));
  v("max_attempts", c.max_attempts, config::in(1, 100000));
  v("meshes", c.meshes);
}

}  // namespace

OPO_CONFIG_IO(GeneratorMesh, visit_generator_mesh)
OPO_CONFIG_IO(SceneGeneratorConfig, visit_generator)

Status load_generator_config(const std::string& path, SceneGeneratorConfig* c) { return config::read_config_file(path, c); }

Result<std::string> generate_scene_yaml(std::uint64_t seed, const SceneGeneratorConfig& config,
                                        const std::string& datasets_dir, const std::string& robot_config) {
  return Generator(seed, config, datasets_dir, robot_config).run();
}

}  // namespace opo
