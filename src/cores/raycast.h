// The ray-cast core: Embree finds the nearest triangle for every sample, in coherent packets
// (16 wide where Embree runs AVX-512, else 8) over 32×32 tiles, and writes the packet's results
// straight into the tile's hit arrays. The shading core colours them.
#pragma once

#include <memory>

#include "shadelab/prepare.h"
#include "tile/kernel.h"

namespace shadelab {

// The build quality `auto` gives a mesh of `triangles`: high below 2¹⁸, else medium — what made
// build + trace least, whatever the rays (docs/performance.md, "Time to image": the
// measurements behind the rule; the rays decide only compaction).
BvhQuality auto_bvh_quality(double triangles);

class RaycastCore final : public TileKernel {
 public:
  // 32×32 pixels, 64 packets of 4×4 rays. Embree's tutorials use 8×8; here a 1080p frame with
  // 8×8 tiles spent ~20 % of the floor's time writing the float framebuffer in 96-byte row
  // pieces, much less with 32×32 (docs/performance.md's Benchmarks measure the framebuffer's share of a
  // frame at 32×32: 9–11 %).
  static constexpr int kTileSize = 32;

  // Builds the device and the BVH over ps's triangles (RTC_SCENE_FLAG_ROBUST) with `threads`
  // threads (0: all cores), at `quality` (auto: auto_bvh_quality; `rays`, the primary rays over
  // the frames to come; 0: one frame of ps's camera), compact (RTC_SCENE_FLAG_COMPACT) when
  // the rays are fewer than 16 a triangle; with a progress bar on stderr when `progress` and
  // stderr is a terminal. Throws RunError on an Embree device error.
  // With `refittable`, the BVH is built for refit() (a two-level BVH, Embree's scene quality
  // LOW, the geometry's REFIT): for frames whose vertices move and whose triangles do not.
  explicit RaycastCore(const PreparedScene& ps, int threads = 0,
                       BvhQuality quality = BvhQuality::Auto, double rays = 0,
                       bool progress = false, bool refittable = false);
  ~RaycastCore() override;
  RaycastCore(const RaycastCore&) = delete;
  RaycastCore& operator=(const RaycastCore&) = delete;

  int tile_size() const override { return kTileSize; }
  void trace_tile(const Tile& tile, TileHits& hits) const override;
  void shadow_tile(const Tile& tile, TileHits& hits) const override;
  void finish_frame() override;

  // After ps's positions changed in place (the same array, the same triangles): refits the
  // BVH to them (a refittable core), or builds it again. Returns the seconds it took.
  double update_positions() override;
  bool movable() const override;  // built refittable

  // The most memory Embree held at once (the BVH build's peak).
  std::size_t peak_bytes() const override;
  BvhQuality quality() const;  // the quality built (never auto)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shadelab
