// The film: what a frame keeps from frame to frame (the framebuffer, each thread's scratch of
// one tile's samples), and the box filter that turns a tile's sample colours into pixels.
#pragma once

#include <cstdint>
#include <vector>

#include "shadelab/hits.h"
#include "shadelab/image.h"
#include "shadelab/tiles.h"

namespace shadelab {

// Averages each pixel's samples in `colours` (tile layout) into `image`.
void resolve_tile(const Tile& tile, int spp, const TileColours& colours, Image& image);

// Copies each sample's prim (kMiss for none) into prims[image_sample_index(…)].
void record_prims(const Tile& tile, int width, int spp, const TileHits& hits,
                  std::uint32_t* prims);

// The framebuffer and each thread's SampleBuffer. prepare() sizes them before the frame — the
// framebuffer first touched by the threads in parallel (in huge pages where the kernel gives
// them), each thread's scratch by that thread, OpenMP's threads started — so that a still's timed
// frame is a steady-state frame. It does nothing when the sizes already match.
struct FrameBuffers {
  Image image;
  std::vector<SampleBuffer> scratch;  // per thread

  // `surfaces`: the scratch has the reference's arrays too.
  void prepare(int width, int height, std::size_t tile_samples, int threads,
               bool surfaces = false);
};

}  // namespace shadelab
