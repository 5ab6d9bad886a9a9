#include "opo/sim/collider.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <limits>
#include <stdexcept>
#include <vector>

namespace opo {

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;  // vertex region a
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;  // vertex region b
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;  // edge ab
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;  // vertex region c
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;  // edge ac
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);  // edge bc
  const double denom = 1.0 / (va + vb + vc);  // inside the face
  return a + ab * (vb * denom) + ac * (vc * denom);
}

namespace {

// Per Embree geometry: its object and its triangles' corners.
struct Geometries {
  std::vector<int> object_of_geometry;
  std::vector<std::vector<std::array<Eigen::Vector3d, 3>>> triangles;
};

struct QueryState {
  const Geometries* impl;
  double best = std::numeric_limits<double>::infinity();
  int object = -1;
};

bool closest_triangle(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<QueryState*>(args->userPtr);
  const auto& tri = q->impl->triangles[args->geomID][args->primID];
  const Eigen::Vector3d p(args->query->x, args->query->y, args->query->z);
  const double d = (closest_point_on_triangle(p, tri[0], tri[1], tri[2]) - p).norm();
  if (d >= q->best || d > args->query->radius) return false;
  q->best = d;
  q->object = q->impl->object_of_geometry[args->geomID];
  args->query->radius = static_cast<float>(d);
  return true;
}

}  // namespace

struct MeshCollider::Impl : Geometries {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
};

MeshCollider::MeshCollider(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device) throw std::runtime_error("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const TriangleMesh& m = scene.objects[o].mesh_world;
    std::vector<std::array<Eigen::Vector3d, 3>> tris;
    for (const Eigen::Vector3i& t : m.triangles) {
      std::array<Eigen::Vector3d, 3> c;
      for (int k = 0; k < 3; ++k) c[k] = m.vertices[static_cast<std::size_t>(t[k])].cast<double>();
      if (std::max({c[0].z(), c[1].z(), c[2].z()}) < kFloorLevelM) continue;
      tris.push_back(c);
    }
    if (tris.empty()) continue;
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * tris.size()));
    auto* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), tris.size()));
    for (std::size_t i = 0; i < tris.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        for (int a = 0; a < 3; ++a) v[9 * i + 3 * k + a] = static_cast<float>(tris[i][k][a]);
        idx[3 * i + k] = static_cast<unsigned>(3 * i + k);
      }
    rtcCommitGeometry(g);
    const unsigned gid = rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
    if (impl_->triangles.size() <= gid) {
      impl_->triangles.resize(gid + 1);
      impl_->object_of_geometry.resize(gid + 1, -1);
    }
    impl_->triangles[gid] = std::move(tris);
    impl_->object_of_geometry[gid] = static_cast<int>(o);
  }
  rtcCommitScene(impl_->scene);
}

MeshCollider::~MeshCollider() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

std::optional<MeshCollider::Nearest> MeshCollider::nearest(const Eigen::Vector3d& p, double max_distance_m) const {
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.time = 0.f;
  query.radius = static_cast<float>(max_distance_m);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  QueryState state{impl_.get()};
  state.best = max_distance_m;
  rtcPointQuery(impl_->scene, &query, &context, closest_triangle, &state);
  if (state.object < 0) return std::nullopt;
  return Nearest{state.best, state.object};
}

}  // namespace opo
