#include "base/stopwatch.h"
#include "cores/raycast.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <limits>
#include <type_traits>

#include <fmt/format.h>

#include "base/progress.h"
#include "cores/embree_device.h"
#include "cores/shadow_casters.h"
#include "shadelab/error.h"
#include "shadelab/names.h"
#include "shading/shading.h"

namespace shadelab {

namespace {

// Below this many triangles the SAH builder with spatial splits pays for itself within a frame.
constexpr double kHighQualityBelow = 1u << 18;
// Embree's compact BVH: on the 4M-triangle sphere (flat, 1080p) the still's peak memory went
// from 607 to 380 MiB and the build from ~2.8 to ~1.4–1.9 s, while a frame took ~12 % longer
// (130 → ~148 ms). Building saved ~0.3 µs a triangle, tracing cost ~8 ns more a ray: the compact
// BVH is the faster to an image below ~40 rays a triangle, and is taken below 16.
constexpr double kCompactBelowRaysPerTriangle = 16;

RTCBuildQuality embree_quality(BvhQuality q) {
  switch (q) {
    case BvhQuality::Low:
      return RTC_BUILD_QUALITY_LOW;
    case BvhQuality::High:
      return RTC_BUILD_QUALITY_HIGH;
    default:
      return RTC_BUILD_QUALITY_MEDIUM;
  }
}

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
  EmbreeDevice device;
  RTCScene scene = nullptr;
  bool sixteen = false;
  RTCIntersectContextFlags occlusion_flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;

  // Per triangle, 1 where its points are lit for sure (unshadowed_triangles: a model's ground
  // outside its shadow); empty where none is known to be. Made from the positions, again when
  // they move.
  std::vector<char> lit;

  BvhQuality quality = BvhQuality::Medium;
  bool compact = false;
  bool refittable = false;
  unsigned geometry = RTC_INVALID_GEOMETRY_ID;

  int threads;
  Impl(const PreparedScene& p, int t) : ps(p), device(t), threads(t) {}
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
  }

  template <int W>
  void trace(const Tile& tile, TileHits& hits) const;
  void shadow(const Tile& tile, TileHits& hits) const;
  void find_lit(int threads) {
    lit = ps.lighting.shadow_lights > 0 ? unshadowed_triangles(ps, shadow_casters(ps), threads)
                                        : std::vector<char>();
  }
};

// Occlusion rays, 16 to a packet (rtcOccluded16; Embree splits it where its ISA is 8 wide): a
// block of the tile's samples (a run of one row: coherent) towards one light, each from its
// point's origin (ShadowLanes) — to the light for a point light (t < 1 of the vector to it), to
// infinity for a directional one. A sample whose ray is blocked sees the light with visibility 0.
void RaycastCore::Impl::shadow(const Tile& tile, TileHits& hits) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = occlusion_flags;  // not coherent on AVX-512, where it never ends (embree_device.h)
  alignas(64) RTCRay16 ray;
  alignas(64) int valid[kLanes];
  for (int i = 0; i < kLanes; ++i)  // what every packet shares
    ray.tnear[i] = 0.f, ray.time[i] = 0.f, ray.mask[i] = ~0u, ray.id[i] = 0, ray.flags[i] = 0;
  for_each_shadow_block(ps, tile, hits, [&](const ShadowLanes& S, const Light& light,
                                            float* visible, const int* matters) {
    S.rays(light, ray.org_x, ray.org_y, ray.org_z, ray.dir_x, ray.dir_y, ray.dir_z);
    const float tfar = light.directional ? std::numeric_limits<float>::infinity() : 1.f;
    const auto within = [](float v) { return int(std::abs(v) <= 1e18f); };  // false for NaN
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) {
      // Embree takes (and Debian's build asserts) coordinates of at most 1.8·10¹⁸: a point so
      // far (or not finite) is not traced, and sees the light.
      const int near = within(ray.org_x[i]) & within(ray.org_y[i]) & within(ray.org_z[i]) &
                       within(ray.dir_x[i]) & within(ray.dir_y[i]) & within(ray.dir_z[i]);
      valid[i] = -(matters[i] & near);  // −1: trace the lane
      ray.tfar[i] = tfar;  // Embree marks an occluded ray's tfar: set again each packet
    }
    rtcOccluded16(valid, scene, &context, &ray);
    for (int i = 0; i < kLanes; ++i)
      if (valid[i] && ray.tfar[i] == -std::numeric_limits<float>::infinity()) visible[i] = 0.f;
  }, [&](const std::uint32_t* prim) {
    if (lit.empty()) return false;
    for (int i = 0; i < kLanes; ++i)
      if (prim[i] != kMiss && !lit[prim[i]]) return false;
    return true;
  });
}

template <int W>
void RaycastCore::Impl::trace(const Tile& tile, TileHits& hits) const {
  using P = Packet<W>;
  constexpr int BW = P::kBlockW, BH = P::kBlockH;
  const int spp = ps.spp, k = samples_per_side(spp);
  const CameraFrame& cam = ps.camera;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = kPrimaryRayFlags;
  alignas(64) typename P::RayHit rh;
  alignas(64) int valid[W];
  alignas(64) std::uint32_t prim[W];
  // What every ray of the tile shares is set once: the origin is the eye, the near plane is a
  // view depth (dot(d, forward) = 1: t is view depth).
  for (int lane = 0; lane < W; ++lane) {
    rh.ray.org_x[lane] = rh.ray.org_y[lane] = rh.ray.org_z[lane] = 0.f;
    rh.ray.tnear[lane] = cam.near;
    rh.ray.time[lane] = 0.f;
    rh.ray.mask[lane] = ~0u;
    rh.ray.id[lane] = 0;
    rh.ray.flags[lane] = 0;
  }
  const RayGrid grid(cam);
  const std::size_t tile_w = std::size_t(tile.width()), plane = tile.pixels();
  const int x1 = tile.x1, y1 = tile.y1;
  for (int s = 0; s < spp; ++s) {
    const float ox = sample_offset(s % k, k), oy = sample_offset(s / k, k);
    for (int by = tile.y0; by < tile.y1; by += BH)
      for (int bx = tile.x0; bx < tile.x1; bx += BW) {
        // Branch-free lane loops, so that they vectorise.
#pragma omp simd
        for (int lane = 0; lane < W; ++lane) {
          const int x = bx + (lane & (BW - 1)), y = by + lane / BW;  // BW a power of 2
          valid[lane] = ((x < x1) & (y < y1)) ? -1 : 0;  // & and locals: no branch
          const float u = grid.u(float(x) + ox), v = grid.v(float(y) + oy);
          rh.ray.dir_x[lane] = grid.forward.x + grid.right.x * u + grid.up.x * v;
          rh.ray.dir_y[lane] = grid.forward.y + grid.right.y * u + grid.up.y * v;
          rh.ray.dir_z[lane] = grid.forward.z + grid.right.z * u + grid.up.z * v;
          rh.ray.tfar[lane] = std::numeric_limits<float>::infinity();
          rh.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
          // Embree leaves a miss's u and v as they were: a miss carries b1 = b2 = 0 (hits.h),
          // not what an earlier packet left in this stack frame.
          rh.hit.u[lane] = rh.hit.v[lane] = 0.f;
        }
        P::intersect(valid, scene, &context, &rh);
#pragma omp simd
        for (int lane = 0; lane < W; ++lane)
          prim[lane] = rh.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID ? rh.hit.primID[lane] : kMiss;
        // The packet's rows go into the tile's rows as they are: BW lanes, contiguous.
        const std::size_t first = s * plane + std::size_t(by - tile.y0) * tile_w + (bx - tile.x0);
        const int rows = std::min(BH, tile.y1 - by), cols = std::min(BW, tile.x1 - bx);
        const auto copy_rows = [&](auto width) {  // a constant width: the copies inline
          for (int r = 0; r < rows; ++r) {
            const std::size_t at = first + std::size_t(r) * tile_w;
            const int l = r * BW;
            std::memcpy(hits.prim + at, prim + l, width * sizeof(std::uint32_t));
            std::memcpy(hits.b1 + at, rh.hit.u + l, width * sizeof(float));
            std::memcpy(hits.b2 + at, rh.hit.v + l, width * sizeof(float));
            std::memcpy(hits.depth + at, rh.ray.tfar + l, width * sizeof(float));
          }
        };
        if (cols == BW)
          copy_rows(std::integral_constant<int, BW>{});
        else
          copy_rows(cols);
      }
  }
}

BvhQuality auto_bvh_quality(double triangles) {
  return triangles < kHighQualityBelow ? BvhQuality::High : BvhQuality::Medium;
}

RaycastCore::RaycastCore(const PreparedScene& ps, int threads, BvhQuality quality, double rays,
                         bool progress, bool refittable)
    : impl_(std::make_unique<Impl>(ps, threads)) {
  Impl& m = *impl_;
  m.sixteen = m.device.native_ray16();
  m.occlusion_flags = occlusion_ray_flags(m.device.isa());
  if (rays <= 0) rays = double(ps.camera.width) * ps.camera.height * ps.spp;
  m.quality = quality == BvhQuality::Auto ? auto_bvh_quality(double(ps.triangle_count()))
                                          : quality;
  m.compact = !refittable && rays < kCompactBelowRaysPerTriangle * double(ps.triangle_count());
  m.refittable = refittable;
  // Refit needs Embree's two-level BVH (scene quality LOW), the geometry's own built for refit.
  m.scene = new_robust_scene(m.device,
                             refittable ? RTC_BUILD_QUALITY_LOW : embree_quality(m.quality),
                             m.compact);
  // The prepared arrays themselves when prepare() left the vertex of room Embree's loads need
  // (it does): no copy of the scene, and 28 bytes a vertex and 12 a triangle less. A refittable
  // BVH must read them in place: refit() follows the array.
  const bool shared = ps.positions.capacity() > ps.positions.size();
  if (refittable && !shared)
    throw RunError("a refittable BVH needs the prepared positions with a vertex of room");
  m.geometry = attach_triangles(m.device, m.scene, ps.positions.data(), ps.positions.size(),
                                ps.triangles.data(), ps.triangles.size(), shared,
                                refittable ? RTC_BUILD_QUALITY_REFIT : RTC_BUILD_QUALITY_MEDIUM);
  // The build's progress from Embree's monitor (called from its build threads, with the
  // fraction done): a bar for builds long enough to want one.
  constexpr std::size_t kSteps = 1000;
  Progress bar(fmt::format("BVH ({})", name_of(m.quality)), kSteps, progress);
  std::atomic<std::size_t> shown{0};
  struct Monitor {
    Progress& bar;
    std::atomic<std::size_t>& shown;
  } monitor{bar, shown};
  if (progress)
    rtcSetSceneProgressMonitorFunction(
        m.scene,
        [](void* ptr, double n) {
          Monitor& mon = *static_cast<Monitor*>(ptr);
          const std::size_t target = std::size_t(std::clamp(n, 0.0, 1.0) * kSteps);
          std::size_t was = mon.shown.load();
          while (target > was && !mon.shown.compare_exchange_weak(was, target)) {
          }
          if (target > was) mon.bar.tick(target - was);
          return true;
        },
        &monitor);
  rtcCommitScene(m.scene);
  if (progress) rtcSetSceneProgressMonitorFunction(m.scene, nullptr, nullptr);
  bar.done();
  m.device.throw_if_error();
  m.find_lit(threads);
}

double RaycastCore::update_positions() {
  Impl& m = *impl_;
  const Stopwatch clock;
  if (m.geometry != RTC_INVALID_GEOMETRY_ID) {
    RTCGeometry g = rtcGetGeometry(m.scene, m.geometry);
    rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(g);
  }
  rtcCommitScene(m.scene);
  m.device.throw_if_error();
  m.find_lit(m.threads);
  return clock.seconds();
}

bool RaycastCore::movable() const {
  return impl_->refittable;
}

BvhQuality RaycastCore::quality() const {
  return impl_->quality;
}

RaycastCore::~RaycastCore() = default;

void RaycastCore::trace_tile(const Tile& tile, TileHits& hits) const {
  if (impl_->sixteen)
    impl_->trace<16>(tile, hits);
  else
    impl_->trace<8>(tile, hits);
}

void RaycastCore::shadow_tile(const Tile& tile, TileHits& hits) const {
  impl_->shadow(tile, hits);
}

void RaycastCore::finish_frame() {
  impl_->device.throw_if_error();
}

std::size_t RaycastCore::peak_bytes() const {
  return impl_->device.peak_bytes();
}

}  // namespace shadelab
