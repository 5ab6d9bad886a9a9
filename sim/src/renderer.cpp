#include "opo/sim/renderer.h"

#include <embree3/rtcore.h>

#include <limits>
#include <stdexcept>

namespace opo {

namespace {
constexpr std::uint16_t kNoHit = 65534;  // internal marker (ids are < 65534 or the robot's 65535)

RTCGeometry new_triangle_geometry(RTCDevice device, const TriangleMesh& m) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), m.vertices.size()));
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    v[3 * i] = m.vertices[i].x();
    v[3 * i + 1] = m.vertices[i].y();
    v[3 * i + 2] = m.vertices[i].z();
  }
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), m.triangles.size()));
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) t[3 * i + k] = static_cast<unsigned>(m.triangles[i][k]);
  rtcCommitGeometry(g);
  return g;
}

}  // namespace

struct Renderer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<std::uint16_t> ids;  // by geometry id
  bool committed = false;
};

Renderer::Renderer() : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device) throw std::runtime_error("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);  // static scene: a better BVH pays off
}

Renderer::~Renderer() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

void Renderer::add_mesh(const TriangleMesh& m, std::uint16_t id) {
  RTCGeometry g = new_triangle_geometry(impl_->device, m);
  const unsigned gid = rtcAttachGeometry(impl_->scene, g);
  rtcReleaseGeometry(g);
  if (impl_->ids.size() <= gid) impl_->ids.resize(gid + 1, 0);
  impl_->ids[gid] = id;
  impl_->committed = false;
}

void Renderer::commit() {
  rtcCommitScene(impl_->scene);
  impl_->committed = true;
}

namespace {

RTCScene build_scene(RTCDevice device, const TriangleMesh& m, RTCBuildQuality quality) {
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(scene, quality);
  RTCGeometry g = new_triangle_geometry(device, m);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(scene);
  return scene;
}

}  // namespace

RenderOutput Renderer::render(const PinholeCamera& K, const Eigen::Isometry3d& T_wc) const {
  return render(K, T_wc, TriangleMesh{}, 0);
}

RenderOutput Renderer::render(const PinholeCamera& K, const Eigen::Isometry3d& T_wc, const TriangleMesh& dynamic_mesh,
                              std::uint16_t dynamic_id) const {
  if (!impl_->committed) throw std::logic_error("Renderer::render before commit()");
  RTCScene dyn = dynamic_mesh.triangles.empty() ? nullptr
                                                : build_scene(impl_->device, dynamic_mesh, RTC_BUILD_QUALITY_LOW);
  RenderOutput out;
  out.width = K.width;
  out.height = K.height;
  out.depth_m.assign(static_cast<std::size_t>(K.width) * K.height, 0.0f);
  out.labels.assign(out.depth_m.size(), 0);
  out.cos_incidence.assign(out.depth_m.size(), 0.0f);
  out.shade.assign(out.depth_m.size(), 0.0f);
  const Eigen::Vector3f light = Eigen::Vector3f(0.35f, 0.6f, 1.0f).normalized();
  const Eigen::Matrix3f R = T_wc.linear().cast<float>();
  const Eigen::Vector3f o = T_wc.translation().cast<float>();
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // neighbouring pixels: coherent rays
  // Packets of 8 horizontally adjacent pixels (coherent rays; Embree's 8-wide traversal).
  for (int v = 0; v < K.height; ++v)
    for (int u0 = 0; u0 < K.width; u0 += 8) {
      alignas(32) int valid[8];
      RTCRayHit8 rh;
      for (int k = 0; k < 8; ++k) {
        const int u = u0 + k;
        valid[k] = u < K.width ? -1 : 0;
        const Eigen::Vector3f dc(static_cast<float>((u + 0.5 - K.cx) / K.fx), static_cast<float>((v + 0.5 - K.cy) / K.fy), 1.0f);
        const Eigen::Vector3f d = R * dc;  // not normalised: tfar is then the axial depth
        rh.ray.org_x[k] = o.x();
        rh.ray.org_y[k] = o.y();
        rh.ray.org_z[k] = o.z();
        rh.ray.dir_x[k] = d.x();
        rh.ray.dir_y[k] = d.y();
        rh.ray.dir_z[k] = d.z();
        rh.ray.tnear[k] = 0.0f;
        rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
        rh.ray.mask[k] = 0xFFFFFFFF;
        rh.ray.flags[k] = 0;
        rh.ray.time[k] = 0.0f;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect8(valid, impl_->scene, &ctx, &rh);
      std::uint16_t id[8];
      for (int k = 0; k < 8; ++k)
        id[k] = rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID ? kNoHit : impl_->ids[rh.hit.geomID[k]];
      if (dyn) {  // tfar already holds the static hit: only closer dynamic hits replace it
        for (int k = 0; k < 8; ++k) rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect8(valid, dyn, &ctx, &rh);
        for (int k = 0; k < 8; ++k)
          if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) id[k] = dynamic_id;
      }
      for (int k = 0; k < 8 && u0 + k < K.width; ++k) {
        if (id[k] == kNoHit) continue;
        const std::size_t i = static_cast<std::size_t>(v) * K.width + u0 + k;
        out.depth_m[i] = rh.ray.tfar[k];
        out.labels[i] = id[k];
        const Eigen::Vector3f n(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]);
        const Eigen::Vector3f d(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
        const float nn = n.norm() * d.norm();
        out.cos_incidence[i] = nn > 0 ? std::abs(n.dot(d)) / nn : 0.0f;
        const float ln = n.norm();
        out.shade[i] = ln > 0 ? std::abs(n.dot(light)) / ln : 0.0f;
      }
    }
  if (dyn) rtcReleaseScene(dyn);
  return out;
}

}  // namespace opo
