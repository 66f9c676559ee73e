// One Embree device for the cores that use Embree (ray-cast, reference): made with the thread
// count that --threads gives, its errors kept for the caller to throw, its memory counted.
#pragma once

#include <embree3/rtcore.h>

#include <atomic>
#include <cstddef>
#include <mutex>
#include <string>

#include <glm/glm.hpp>

#include "cores/embree_isa.h"

namespace shadelab {

// The context flags of shadelab's packets. Primary rays: coherent (a 4×4 or 4×2 block of one
// tile, from the eye). Occlusion rays (a run of one row of a tile towards one light): coherent
// too, but not in Embree's AVX-512 kernels, whose coherent occlusion traversal
// (BVHNIntersectorKHybrid::occludedCoherent, Embree 3.13.5) never ends when GCC before 14 built
// it, as Debian's was: the 16-bit lane mask read into a 64-bit register keeps stray high bits,
// so the loop over the packet's octants never runs out of lanes (Embree's fix, in its own tree
// since December 2025, masks it to 16 bits). The incoherent path has no such loop and passes
// every shadow test on AVX-512; the SSE, AVX and AVX2 kernels hold their masks in vector
// registers, where movemask gives clean bits, and keep the faster coherent path. The coherent
// intersection path has the loop too but was not miscompiled (every primary-ray test passes on
// AVX-512). docs/DESIGN.md, "Embree's kernels", says how this was found, docs/performance.md
// what the flag costs.
constexpr RTCIntersectContextFlags kPrimaryRayFlags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
constexpr RTCIntersectContextFlags occlusion_ray_flags(EmbreeIsa isa) {
  return isa == EmbreeIsa::Avx512 ? RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT
                                  : RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
}

class EmbreeDevice {
 public:
  // `threads` Embree threads build the BVH (0: all cores), configured as
  // embree_device_config(threads) says (cores/embree_isa.h: SHADELAB_EMBREE_CONFIG too).
  // Throws InputError for a configuration variable it refuses, RunError when Embree cannot
  // make a device.
  explicit EmbreeDevice(int threads = 0);
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }
  // The kernel set Embree runs for this device (its configuration on this CPU).
  EmbreeIsa isa() const { return isa_; }
  bool native_ray16() const;
  // Throws RunError naming the first error Embree reported, if any.
  void throw_if_error();
  // The most memory Embree held at once (its memory monitor).
  std::size_t peak_bytes() const { return std::size_t(peak_bytes_.load()); }

 private:
  static void on_error(void* user, RTCError code, const char* what);
  static bool on_memory(void* user, std::ptrdiff_t delta, bool);

  RTCDevice device_ = nullptr;
  EmbreeIsa isa_ = EmbreeIsa::Sse2;
  std::mutex error_mutex_;
  std::string error_;
  std::atomic<std::ptrdiff_t> bytes_{0}, peak_bytes_{0};
};

// A new scene with RTC_SCENE_FLAG_ROBUST (no ray slips between two triangles sharing an edge),
// and RTC_SCENE_FLAG_COMPACT when `compact` (a smaller BVH, built faster, traced slower).
RTCScene new_robust_scene(EmbreeDevice& device, RTCBuildQuality quality, bool compact = false);

// Attaches a triangle geometry over `positions` and `triangles` to `scene`; returns its
// geometry id. `shared`: Embree reads the caller's arrays, which must outlive the scene, and
// `positions` must have one readable vertex past the last (Embree loads the last vertex's 12
// bytes as 16); otherwise they are copied into Embree's own padded buffers. `geometry_quality`
// is the geometry's own (REFIT for a BVH that follows moving vertices). Empty geometry
// attaches nothing: returns RTC_INVALID_GEOMETRY_ID.
unsigned attach_triangles(EmbreeDevice& device, RTCScene scene, const glm::vec3* positions,
                          std::size_t vertices, const glm::uvec3* triangles, std::size_t count,
                          bool shared = false,
                          RTCBuildQuality geometry_quality = RTC_BUILD_QUALITY_MEDIUM);

}  // namespace shadelab
