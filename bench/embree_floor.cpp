#include "embree_floor.h"

#include <embree3/rtcore.h>
#include <omp.h>

#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "cores/embree_device.h"
#include "cores/embree_isa.h"

namespace shadelab::bench {

struct EmbreeFloor::Impl {
  FloorOptions options;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  bool sixteen = false;
  std::vector<std::uint32_t> prim;  // per pixel

  template <class RayHit, int N>
  std::size_t trace(const CameraFrame& cam);
};

EmbreeFloor::EmbreeFloor(const std::vector<glm::vec3>& positions,
                         const std::vector<glm::uvec3>& triangles, const FloorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  // The core's own configuration (threads, then SHADELAB_EMBREE_CONFIG) and, below, its flags:
  // a change to either shows in both.
  const std::string config = embree_device_config(options.threads);
  m.device = rtcNewDevice(config.c_str());
  if (!m.device) throw std::runtime_error("floor: rtcNewDevice failed");
  m.sixteen = rtcGetDeviceProperty(m.device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED);
  m.scene = rtcNewScene(m.device);
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(m.scene,
                          options.high_quality ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  void* v = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                    3 * sizeof(float), positions.size());
  void* i = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                    3 * sizeof(unsigned), triangles.size());
  std::memcpy(v, positions.data(), positions.size() * sizeof(glm::vec3));
  std::memcpy(i, triangles.data(), triangles.size() * sizeof(glm::uvec3));
  rtcCommitGeometry(g);
  rtcAttachGeometry(m.scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(m.scene);
}

EmbreeFloor::~EmbreeFloor() {
  rtcReleaseScene(impl_->scene);
  rtcReleaseDevice(impl_->device);
}

int EmbreeFloor::packet_size() const {
  return impl_->sixteen ? 16 : 8;
}

template <class RayHit, int N>
std::size_t EmbreeFloor::Impl::trace(const CameraFrame& cam) {
  const int W = cam.width, H = cam.height, T = options.tile;
  const int pw = options.packet_w, ph = N / options.packet_w;
  prim.resize(std::size_t(W) * H);
  const int tiles_x = (W + T - 1) / T, tiles = tiles_x * ((H + T - 1) / T);
  // d = forward + right·(x·sx − ax) + up·(ay − y·sy) at pixel centres: dot(d, forward) = 1.
  const float ax = cam.tan_half_fov * cam.aspect, ay = cam.tan_half_fov;
  const float sx = 2.f * ax / float(W), sy = 2.f * ay / float(H);
  std::size_t hits = 0;
#pragma omp parallel num_threads(options.threads) reduction(+ : hits)
  {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = kPrimaryRayFlags;
    alignas(64) RayHit rh;
    alignas(64) int valid[N];
    std::vector<std::uint32_t> tile_prim(std::size_t(T) * T);
    for (int l = 0; l < N; ++l) {  // what every ray shares, once
      rh.ray.org_x[l] = rh.ray.org_y[l] = rh.ray.org_z[l] = 0.f;
      rh.ray.tnear[l] = cam.near;
      rh.ray.time[l] = 0.f;
      rh.ray.mask[l] = ~0u;
      rh.ray.id[l] = 0;
      rh.ray.flags[l] = 0;
    }
#pragma omp for schedule(dynamic, 16)
    for (int t = 0; t < tiles; ++t) {
      const int x0 = (t % tiles_x) * T, y0 = (t / tiles_x) * T;
      const int x1 = std::min(W, x0 + T), y1 = std::min(H, y0 + T);
      for (int by = y0; by < y1; by += ph)
        for (int bx = x0; bx < x1; bx += pw) {
#pragma omp simd
          for (int l = 0; l < N; ++l) {
            const int x = bx + l % pw, y = by + l / pw;
            valid[l] = ((x < x1) & (y < y1)) ? -1 : 0;  // no branch: the lanes vectorise
            const float u = (float(x) + 0.5f) * sx - ax, v = ay - (float(y) + 0.5f) * sy;
            rh.ray.dir_x[l] = cam.forward.x + cam.right.x * u + cam.up.x * v;
            rh.ray.dir_y[l] = cam.forward.y + cam.right.y * u + cam.up.y * v;
            rh.ray.dir_z[l] = cam.forward.z + cam.right.z * u + cam.up.z * v;
            rh.ray.tfar[l] = std::numeric_limits<float>::infinity();
            rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
          }
          if constexpr (N == 16)
            rtcIntersect16(valid, scene, &context, &rh);
          else
            rtcIntersect8(valid, scene, &context, &rh);
          for (int l = 0; l < N; ++l) {
            const int x = bx + l % pw, y = by + l / pw;
            if (!valid[l]) continue;
            const bool hit = rh.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID;
            const std::size_t at = options.image_prims ? std::size_t(y) * W + x
                                                       : std::size_t(y - y0) * T + (x - x0);
            (options.image_prims ? prim.data() : tile_prim.data())[at] =
                hit ? rh.hit.primID[l] : ~0u;
            hits += hit;
          }
        }
    }
  }
  return hits;
}

std::size_t EmbreeFloor::frame(const CameraFrame& camera) {
  return impl_->sixteen ? impl_->trace<RTCRayHit16, 16>(camera)
                        : impl_->trace<RTCRayHit8, 8>(camera);
}

}  // namespace shadelab::bench
