#include "opo/sim/mesh.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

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

}  // namespace opo
