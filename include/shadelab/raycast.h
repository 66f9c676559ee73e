// The ray-cast core: Embree finds the nearest triangle for every sample, in coherent packets
// (16 wide where Embree runs AVX-512, else 8) over 32×32 tiles. It returns hits; the shading core
// colours them.
#pragma once

#include <memory>

#include "shadelab/film.h"
#include "shadelab/shading.h"

namespace shadelab {

class RaycastCore {
 public:
  // 32×32 pixels, 64 packets of 4×4 rays. Embree's tutorials use 8×8; here a 1080p frame with
  // 8×8 tiles spent ~20 % of the floor's time writing the float framebuffer in 96-byte row
  // pieces, with 32×32 ~3 % (bench: floor, floor_write and render at each size, one run).
  static constexpr int kTileSize = 32;

  // Builds the device and the BVH over ps's triangles (RTC_SCENE_FLAG_ROBUST) with `threads`
  // threads (0: all cores). Throws RunError on an Embree device error.
  explicit RaycastCore(const PreparedScene& ps, int threads = 0);
  ~RaycastCore();
  RaycastCore(const RaycastCore&) = delete;
  RaycastCore& operator=(const RaycastCore&) = delete;

  // Fills hits for one tile of at most kTileSize² pixels (film.h layout). Thread-safe.
  void trace_tile(const Tile& tile, Hit* hits) const;
  // The frame: trace, shade and resolve every tile into buffers.image (the buffers reused when
  // their sizes match); `prims` as render_tiles() takes it.
  void render(int threads, Progress& progress, FrameBuffers& buffers,
              std::uint32_t* prims = nullptr) const;
  Image render(int threads, Progress& progress) const {
    FrameBuffers buffers;
    render(threads, progress, buffers);
    return std::move(buffers.image);
  }

  // The ray-cast core's floor: the same packets over the same tiles, hits written, no shading.
  // Returns the number of samples that hit something (so the work cannot be optimised away).
  std::size_t trace_frame(int threads) const;

  int packet_width() const;
  // Bytes Embree holds for the scene (its memory monitor), and the most it held.
  std::size_t embree_bytes() const;
  std::size_t embree_peak_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shadelab
