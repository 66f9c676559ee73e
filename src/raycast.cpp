#include "shadelab/raycast.h"

#include <embree3/rtcore.h>

#include <omp.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <string>

#include <fmt/format.h>

#include "shadelab/error.h"

namespace shadelab {

namespace {

// Below this many triangles the SAH builder with spatial splits pays for itself within a frame.
constexpr std::size_t kHighQualityBelow = 1u << 18;

template <int W>
struct Packet;
template <>
struct Packet<8> {
  using RayHit = RTCRayHit8;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) {
    rtcIntersect8(valid, s, c, r);
  }
  static constexpr int kBlockW = 4, kBlockH = 2;
};
template <>
struct Packet<16> {
  using RayHit = RTCRayHit16;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) {
    rtcIntersect16(valid, s, c, r);
  }
  static constexpr int kBlockW = 4, kBlockH = 4;
};

}  // namespace

struct RaycastCore::Impl {
  const PreparedScene& ps;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  int width = 8;
  std::mutex error_mutex;
  std::string error;  // the first device error, if any
  std::atomic<std::ptrdiff_t> bytes{0}, peak_bytes{0};

  explicit Impl(const PreparedScene& p) : ps(p) {}

  static void on_error(void* user, RTCError code, const char* what) {
    auto* self = static_cast<Impl*>(user);
    std::lock_guard<std::mutex> lock(self->error_mutex);
    if (self->error.empty())
      self->error = fmt::format("Embree error {}: {}", int(code), what ? what : "");
  }
  static bool on_memory(void* user, std::ptrdiff_t delta, bool) {
    auto* self = static_cast<Impl*>(user);
    const std::ptrdiff_t now = self->bytes.fetch_add(delta) + delta;
    std::ptrdiff_t peak = self->peak_bytes.load();
    while (now > peak && !self->peak_bytes.compare_exchange_weak(peak, now)) {
    }
    return true;  // never refuse: running out of memory shows as std::bad_alloc, exit 3
  }
  void throw_if_error() {
    std::lock_guard<std::mutex> lock(error_mutex);
    if (!error.empty()) throw RunError(error);
  }

  template <int W>
  void trace(const Tile& tile, Hit* hits) const {
    using P = Packet<W>;
    constexpr int BW = P::kBlockW, BH = P::kBlockH;
    const int spp = ps.spp, k = samples_per_side(spp);
    const CameraFrame& cam = ps.camera;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) typename P::RayHit rh;
    alignas(64) int valid[W];
    // What every ray of the tile shares is set once: the origin is the eye, the near plane is
    // a view depth (dot(d, forward) = 1: t is view depth).
    for (int lane = 0; lane < W; ++lane) {
      rh.ray.org_x[lane] = rh.ray.org_y[lane] = rh.ray.org_z[lane] = 0.f;
      rh.ray.tnear[lane] = cam.near;
      rh.ray.time[lane] = 0.f;
      rh.ray.mask[lane] = ~0u;
      rh.ray.id[lane] = 0;
      rh.ray.flags[lane] = 0;
    }
    // d = forward + right·(ndc_x·tan·aspect) + up·(ndc_y·tan), ndc as CameraFrame::ndc.
    const float sx = 2.f * cam.tan_half_fov * cam.aspect / float(cam.width),
                sy = 2.f * cam.tan_half_fov / float(cam.height);
    const float ax = cam.tan_half_fov * cam.aspect, ay = cam.tan_half_fov;
    const std::size_t tile_w = std::size_t(tile.width());
    for (int s = 0; s < spp; ++s) {
      const float ox = sample_offset(s % k, k), oy = sample_offset(s / k, k);
      for (int by = tile.y0; by < tile.y1; by += BH)
        for (int bx = tile.x0; bx < tile.x1; bx += BW) {
          // Branch-free lane loops, so that the compiler can vectorise them.
          for (int lane = 0; lane < W; ++lane) {
            const int x = bx + lane % BW, y = by + lane / BW;
            valid[lane] = x < tile.x1 && y < tile.y1 ? -1 : 0;
            const float u = (float(x) + ox) * sx - ax, v = ay - (float(y) + oy) * sy;
            rh.ray.dir_x[lane] = cam.forward.x + cam.right.x * u + cam.up.x * v;
            rh.ray.dir_y[lane] = cam.forward.y + cam.right.y * u + cam.up.y * v;
            rh.ray.dir_z[lane] = cam.forward.z + cam.right.z * u + cam.up.z * v;
            rh.ray.tfar[lane] = std::numeric_limits<float>::infinity();
            rh.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
          }
          P::intersect(valid, scene, &context, &rh);
          const bool whole = bx + BW <= tile.x1 && by + BH <= tile.y1;
          for (int lane = 0; lane < W; ++lane) {
            if (!whole && !valid[lane]) continue;
            const int x = bx + lane % BW, y = by + lane / BW;
            const bool hit = rh.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID;
            hits[(std::size_t(y - tile.y0) * tile_w + std::size_t(x - tile.x0)) * spp + s] =
                Hit{hit ? rh.hit.primID[lane] : Hit::kMiss, rh.hit.u[lane], rh.hit.v[lane],
                    rh.ray.tfar[lane]};
          }
        }
    }
  }
};

RaycastCore::RaycastCore(const PreparedScene& ps, int threads)
    : impl_(std::make_unique<Impl>(ps)) {
  Impl& m = *impl_;
  // Embree's own threads build the BVH: as many as the frame's, so --threads governs it too.
  const std::string config = threads > 0 ? fmt::format("threads={}", threads) : std::string();
  m.device = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!m.device)
    throw RunError(
        fmt::format("Embree: cannot create a device (error {})", int(rtcGetDeviceError(nullptr))));
  rtcSetDeviceErrorFunction(m.device, &Impl::on_error, &m);
  rtcSetDeviceMemoryMonitorFunction(m.device, &Impl::on_memory, &m);
  m.width = rtcGetDeviceProperty(m.device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) ? 16 : 8;

  m.scene = rtcNewScene(m.device);
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(m.scene, ps.triangle_count() < kHighQualityBelow
                                       ? RTC_BUILD_QUALITY_HIGH
                                       : RTC_BUILD_QUALITY_MEDIUM);
  if (ps.triangle_count() > 0) {
    RTCGeometry g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree's own buffers: it pads them so its 16-byte loads of the last vertex stay inside.
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), ps.positions.size()));
    auto* i = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), ps.triangles.size()));
    if (v && i) {
      std::memcpy(v, ps.positions.data(), ps.positions.size() * sizeof(glm::vec3));
      std::memcpy(i, ps.triangles.data(), ps.triangles.size() * sizeof(glm::uvec3));
    }
    rtcCommitGeometry(g);
    rtcAttachGeometry(m.scene, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(m.scene);
  m.throw_if_error();
}

RaycastCore::~RaycastCore() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

int RaycastCore::packet_width() const {
  return impl_->width;
}

void RaycastCore::trace_tile(const Tile& tile, Hit* hits) const {
  if (impl_->width == 16)
    impl_->trace<16>(tile, hits);
  else
    impl_->trace<8>(tile, hits);
}

std::size_t RaycastCore::trace_frame(int threads) const {
  const PreparedScene& ps = impl_->ps;
  std::size_t hit_count = 0;
  const int tile = kTileSize;
  const int nthreads = resolve_threads(threads);
  std::vector<std::size_t> per_thread(std::size_t(nthreads) * 8, 0);  // 64 bytes apart
  for_each_tile(ps.camera.width, ps.camera.height, tile, nthreads,
                std::size_t(tile) * tile * ps.spp, [&](const Tile& t, Hit* hits, glm::vec3*) {
                  trace_tile(t, hits);
                  const std::size_t n = std::size_t(t.width()) * t.height() * ps.spp;
                  std::size_t hit = 0;
                  for (std::size_t i = 0; i < n; ++i) hit += hits[i].prim != Hit::kMiss;
                  per_thread[std::size_t(omp_get_thread_num()) * 8] += hit;
                });
  for (std::size_t i = 0; i < per_thread.size(); i += 8) hit_count += per_thread[i];
  return hit_count;
}

std::size_t RaycastCore::embree_bytes() const {
  return impl_->bytes.load();
}
std::size_t RaycastCore::embree_peak_bytes() const {
  return impl_->peak_bytes.load();
}

void RaycastCore::render(int threads, Progress& progress, FrameBuffers& buffers,
                         std::uint32_t* prims) const {
  render_tiles(
      impl_->ps, kTileSize, threads, progress, buffers,
      [this](const Tile& tile, Hit* hits) { trace_tile(tile, hits); }, prims);
  impl_->throw_if_error();
}

}  // namespace shadelab
