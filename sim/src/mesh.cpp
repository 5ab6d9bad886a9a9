#include "opo/sim/mesh.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <filesystem>

#include "opo/core/geometry.h"

namespace opo {

std::pair<Eigen::Vector3f, Eigen::Vector3f> TriangleMesh::bounds() const {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (const auto& v : vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return {lo, hi};
}

TriangleMesh TriangleMesh::transformed(const Eigen::Isometry3d& T, double scale) const {
  TriangleMesh m = *this;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  for (auto& v : m.vertices) v = R * (static_cast<float>(scale) * v) + t;
  return m;
}

void TriangleMesh::append(const TriangleMesh& o) {
  const int base = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), o.vertices.begin(), o.vertices.end());
  for (const auto& t : o.triangles) triangles.push_back(t + Eigen::Vector3i::Constant(base));
}

TriangleMesh TriangleMesh::box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.triangles.emplace_back(t[0], t[1], t[2]);
  return m;
}

Result<TriangleMesh> load_mesh(const std::string& path) {
  if (!std::filesystem::exists(path)) return Status::not_found("mesh '" + path + "' does not exist");
  Assimp::Importer imp;
  imp.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);  // keep the file's Z_UP
  const aiScene* scene = imp.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                                aiProcess_PreTransformVertices);
  if (!scene || !scene->mRootNode || scene->mNumMeshes == 0) {
    return Status::parse_error("mesh '" + path + "' cannot be read: " + imp.GetErrorString());
  }
  TriangleMesh out;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) out.vertices.emplace_back(am->mVertices[v].x, am->mVertices[v].y, am->mVertices[v].z);
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      out.triangles.emplace_back(base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]);
    }
  }
  if (out.triangles.empty()) return Status::parse_error("mesh '" + path + "' has no triangles");
  return out;
}

GravityBox mesh_box(const TriangleMesh& m, const Eigen::Vector3d& xyz, double yaw) {
  const auto [lo, hi] = m.bounds();
  GravityBox b;
  const Eigen::Vector3d c_local = 0.5 * (lo + hi).cast<double>();
  b.extent = (hi - lo).cast<double>();
  b.yaw_rad = yaw;
  b.center = xyz + Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * c_local;
  return b;
}

std::vector<double> mesh_equivalent_yaws(const TriangleMesh& m, double yaw, double area_tolerance) {
  std::vector<double> out;
  if (m.vertices.empty()) return out;
  auto area = [&](double a) {
    const double c = std::cos(a), s = std::sin(a);
    double x0 = 1e18, x1 = -1e18, y0 = 1e18, y1 = -1e18;
    for (const auto& v : m.vertices) {
      const double x = c * v.x() + s * v.y(), y = -s * v.x() + c * v.y();
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
    return (x1 - x0) * (y1 - y0);
  };
  // A(theta) has period 90 degrees; sample it every half degree and refine each local minimum.
  constexpr int kSteps = 180;
  constexpr double kStep = 0.5 * kPi / kSteps;
  std::vector<double> a(kSteps);
  for (int k = 0; k < kSteps; ++k) a[k] = area(k * kStep);
  const double limit = (1.0 + area_tolerance) * a[0];
  for (int k = 0; k < kSteps; ++k) {
    const double prev = a[(k + kSteps - 1) % kSteps], next = a[(k + 1) % kSteps];
    if (!(a[k] <= prev && a[k] < next)) continue;
    // Golden-section refinement within one step on either side.
    double lo = (k - 1) * kStep, hi = (k + 1) * kStep;
    for (int it = 0; it < 30; ++it) {
      const double m1 = hi - 0.618034 * (hi - lo), m2 = lo + 0.618034 * (hi - lo);
      if (area(m1) < area(m2)) hi = m2;
      else lo = m1;
    }
    // A box turned by 90 degrees is the same box: theta in (-45, 45] degrees.
    const double theta = std::remainder(0.5 * (lo + hi), 0.5 * kPi);
    if (area(theta) <= limit) out.push_back(yaw + theta);
  }
  return out;
}

}  // namespace opo
