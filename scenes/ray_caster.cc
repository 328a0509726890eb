#include "scenes/ray_caster.h"

#include <embree3/rtcore.h>
#include <omp.h>

#include <algorithm>
#include <string>

#include "base/error.h"
#include "scenes/internal/embree_scene.h"

namespace aeroscan::scenes {

struct RayCaster::Impl : internal::EmbreeScene {
  explicit Impl(const Mesh& mesh) : EmbreeScene(mesh, RTC_BUILD_QUALITY_HIGH, /*robust=*/true) {}
};

namespace {

void ToEmbree(const Ray& r, RTCRay* e) {
  e->org_x = r.origin.x();
  e->org_y = r.origin.y();
  e->org_z = r.origin.z();
  e->dir_x = r.direction.x();
  e->dir_y = r.direction.y();
  e->dir_z = r.direction.z();
  e->tnear = r.t_near;
  e->tfar = r.t_far;
  e->time = 0;
  e->mask = 0xFFFFFFFFu;
  e->id = 0;
  e->flags = 0;
}

Hit FromEmbree(const RTCRayHit& rh) {
  Hit h;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    h.triangle = static_cast<int>(rh.hit.primID);
    h.t = rh.ray.tfar;
    h.u = rh.hit.u;
    h.v = rh.hit.v;
  }
  return h;
}

int ThreadCount(int threads) { return threads > 0 ? threads : omp_get_max_threads(); }

// Rays per chunk handed to Embree's stream API; large enough to amortise the
// call, small enough to balance across threads.
constexpr int kChunk = 256;

}  // namespace

RayCaster::RayCaster(const Mesh& mesh) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) {
    throw BadInputError("ray casting needs a mesh with at least one triangle");
  }
  impl_ = std::make_unique<Impl>(mesh);
  triangle_count_ = static_cast<int>(mesh.triangles.size());
}

RayCaster::~RayCaster() = default;

Hit RayCaster::Intersect(const Ray& ray) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  ToEmbree(ray, &rh.ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  return FromEmbree(rh);
}

bool RayCaster::Occluded(const Ray& ray) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay r;
  ToEmbree(ray, &r);
  rtcOccluded1(impl_->scene, &context, &r);
  return r.tfar < 0;  // Embree sets tfar to -inf on occlusion
}

bool RayCaster::Occluded(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double epsilon) const {
  const Eigen::Vector3d d = b - a;
  const double length = d.norm();
  if (length <= 2 * epsilon) return false;
  Ray ray;
  ray.origin = a.cast<float>();
  ray.direction = (d / length).cast<float>();
  ray.t_near = static_cast<float>(epsilon);
  ray.t_far = static_cast<float>(length - epsilon);
  return Occluded(ray);
}

std::vector<Hit> RayCaster::Intersect(const std::vector<Ray>& rays, int threads) const {
  std::vector<Hit> hits(rays.size());
  const long n = static_cast<long>(rays.size());
#pragma omp parallel for schedule(dynamic, 4) num_threads(ThreadCount(threads))
  for (long begin = 0; begin < n; begin += kChunk) {
    const int count = static_cast<int>(std::min<long>(kChunk, n - begin));
    RTCRayHit buffer[kChunk];
    for (int i = 0; i < count; ++i) {
      ToEmbree(rays[begin + i], &buffer[i].ray);
      buffer[i].hit.geomID = RTC_INVALID_GEOMETRY_ID;
      buffer[i].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcIntersect1M(impl_->scene, &context, buffer, count, sizeof(RTCRayHit));
    for (int i = 0; i < count; ++i) hits[begin + i] = FromEmbree(buffer[i]);
  }
  return hits;
}

std::vector<char> RayCaster::Occluded(const std::vector<Ray>& rays, int threads) const {
  std::vector<char> occluded(rays.size());
  const long n = static_cast<long>(rays.size());
#pragma omp parallel for schedule(dynamic, 4) num_threads(ThreadCount(threads))
  for (long begin = 0; begin < n; begin += kChunk) {
    const int count = static_cast<int>(std::min<long>(kChunk, n - begin));
    RTCRay buffer[kChunk];
    for (int i = 0; i < count; ++i) ToEmbree(rays[begin + i], &buffer[i]);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcOccluded1M(impl_->scene, &context, buffer, count, sizeof(RTCRay));
    for (int i = 0; i < count; ++i) occluded[begin + i] = buffer[i].tfar < 0;
  }
  return occluded;
}

void RayCaster::Intersect16(const Ray* rays, const bool* valid, Hit* hits) const {
  alignas(64) RTCRayHit16 rh;
  alignas(64) int mask[16];
  for (int i = 0; i < 16; ++i) {
    mask[i] = valid[i] ? -1 : 0;
    const Ray& r = rays[i];
    rh.ray.org_x[i] = r.origin.x();
    rh.ray.org_y[i] = r.origin.y();
    rh.ray.org_z[i] = r.origin.z();
    rh.ray.dir_x[i] = r.direction.x();
    rh.ray.dir_y[i] = r.direction.y();
    rh.ray.dir_z[i] = r.direction.z();
    rh.ray.tnear[i] = r.t_near;
    rh.ray.tfar[i] = r.t_far;
    rh.ray.time[i] = 0;
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.id[i] = i;
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(mask, impl_->scene, &context, &rh);
  for (int i = 0; i < 16; ++i) {
    Hit h;
    if (valid[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
      h.triangle = static_cast<int>(rh.hit.primID[i]);
      h.t = rh.ray.tfar[i];
      h.u = rh.hit.u[i];
      h.v = rh.hit.v[i];
    }
    hits[i] = h;
  }
}

void RayCaster::Occluded16(const Ray* rays, const bool* valid, bool* occluded) const {
  alignas(64) RTCRay16 r16;
  alignas(64) int mask[16];
  for (int i = 0; i < 16; ++i) {
    mask[i] = valid[i] ? -1 : 0;
    const Ray& r = rays[i];
    r16.org_x[i] = r.origin.x();
    r16.org_y[i] = r.origin.y();
    r16.org_z[i] = r.origin.z();
    r16.dir_x[i] = r.direction.x();
    r16.dir_y[i] = r.direction.y();
    r16.dir_z[i] = r.direction.z();
    r16.tnear[i] = r.t_near;
    r16.tfar[i] = r.t_far;
    r16.time[i] = 0;
    r16.mask[i] = 0xFFFFFFFFu;
    r16.id[i] = i;
    r16.flags[i] = 0;
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcOccluded16(mask, impl_->scene, &context, &r16);
  for (int i = 0; i < 16; ++i) occluded[i] = valid[i] && r16.tfar[i] < 0;
}

}  // namespace aeroscan::scenes
