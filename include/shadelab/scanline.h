// The scanline core: the classic scan-conversion renderer of the course notes. It samples the
// same points as the ray-cast core and hands the same hits — triangle, barycentrics of the
// original triangle, view depth — to the same shading core.
//
// Per frame: vertices to clip space (w = view depth); triangles crossing the near plane clipped
// in homogeneous space against w = near (nothing behind the eye wraps around); the rest divided
// to screen coordinates in double precision (vertices 10⁶ pixels off screen lose nothing);
// triangles binned to tiles. Per tile, each triangle is scan-converted row by row at the sample
// rows: span ends from the edge intercepts, attributes stepped along the edges (I4, I5) and
// across the span (Ip) — as a/w and 1/w (perspective-correct, default) or as a (screen-space,
// the notes' classic form). A top-left fill rule makes a sample on an edge shared by two
// triangles belong to exactly one; the depth test keeps the largest 1/w, i.e. the nearest view
// depth, the quantity the ray-cast core's t is.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "shadelab/film.h"
#include "shadelab/shading.h"

namespace shadelab {

struct ScanlineOptions {
  bool screen_space = false;  // interpolate attributes linearly in screen space (the notes' form)
};

class ScanlineCore {
 public:
  // Screen tiles a thread owns whole; 32² pixels keep a tile's hits in L2 at 16 spp.
  static constexpr int kTileSize = 32;

  explicit ScanlineCore(const PreparedScene& ps, ScanlineOptions options = {});
  ~ScanlineCore();
  ScanlineCore(const ScanlineCore&) = delete;
  ScanlineCore& operator=(const ScanlineCore&) = delete;

  // The frame: project, clip, bin, then scan-convert, shade and resolve every tile into
  // buffers.image (the buffers reused when their sizes match, as are the core's per-frame
  // ones). `prims` as render_tiles() takes it.
  void render(int threads, Progress& progress, FrameBuffers& buffers,
              std::uint32_t* prims = nullptr);
  Image render(int threads, Progress& progress) {
    FrameBuffers buffers;
    render(threads, progress, buffers);
    return std::move(buffers.image);
  }

  // For tests: count, per image sample, how many times a triangle's span covered it (before the
  // depth test). `counts` must hold W·H·spp zeros; nullptr stops counting.
  void count_coverage(std::uint32_t* counts) { coverage_ = counts; }

 private:
  struct Frame;
  const PreparedScene& ps_;
  std::unique_ptr<Frame> frame_;  // per-frame buffers, kept so the next frame reuses them
  ScanlineOptions options_;
  std::uint32_t* coverage_ = nullptr;
};

}  // namespace shadelab
