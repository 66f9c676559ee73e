// The scanline core: the classic scan-conversion renderer of the course notes. It samples the
// same points as the ray-cast core and hands the same hits — triangle, barycentrics of the
// original triangle, view depth — to the same shading core.
//
// Per frame: vertices to clip space (w = view depth); triangles crossing the near plane clipped
// in homogeneous space against w = near (nothing behind the eye wraps around); the rest divided
// to screen coordinates in double precision (vertices 10⁶ pixels off screen lose nothing);
// triangles binned to tiles. Per tile, each triangle is scan-converted row by row at the sample
// rows: span ends from the edge intercepts; the notes' I4, I5 (the edges' values at the row)
// and Ip (across the span) evaluated at each sample from the span's start and its column, not
// stepped, so nothing accumulates along an edge or a span — as a/w and 1/w
// (perspective-correct, default) or as a (screen-space, the notes' classic form). A top-left fill rule makes a sample on an edge shared by two
// triangles belong to exactly one; the depth test keeps the largest 1/w, i.e. the nearest view
// depth, the quantity the ray-cast core's t is.
#pragma once

#include <cstdint>
#include <memory>

#include "cores/shadow_maps.h"
#include "shadelab/prepare.h"
#include "tile/kernel.h"

namespace shadelab {

struct ScanlineOptions {
  bool screen_space = false;  // interpolate attributes linearly in screen space (the notes' form)
};

class ScanlineCore final : public TileKernel {
 public:
  // Screen tiles a thread owns whole; 32² pixels keep a tile's hits in L2 at 16 spp.
  static constexpr int kTileSize = 32;

  explicit ScanlineCore(const PreparedScene& ps, ScanlineOptions options = {});
  ~ScanlineCore() override;
  ScanlineCore(const ScanlineCore&) = delete;
  ScanlineCore& operator=(const ScanlineCore&) = delete;

  int tile_size() const override { return kTileSize; }
  // Projects, clips and bins the frame's triangles (the bins kept, so that the next frame reuses
  // their memory). Throws RunError when the bins cannot fit in memory.
  void begin_frame(int threads) override;
  // Scan-converts the tile's bin. Needs begin_frame() first.
  void trace_tile(const Tile& tile, TileHits& hits) const override;
  // The samples' visibility of each shadowing light from its shadow map (rendered, with the
  // bins, in begin_frame).
  void shadow_tile(const Tile& tile, TileHits& hits) const override;

  // For tests: count, per image sample, how many times a triangle's span covered it (before the
  // depth test). `counts` must hold W·H·spp zeros; nullptr stops counting.
  void count_coverage(std::uint32_t* counts) { coverage_ = counts; }

 private:
  struct Bins;  // the frame's projected vertices, clipped pieces and per-tile bins
  const PreparedScene& ps_;
  std::unique_ptr<Bins> bins_;
  std::unique_ptr<ShadowMaps> shadow_maps_;  // when a light casts shadows
  ScanlineOptions options_;
  std::uint32_t* coverage_ = nullptr;
};

}  // namespace shadelab
