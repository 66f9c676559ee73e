// The film: what a frame keeps from frame to frame (the framebuffer, each thread's scratch of
// one tile's samples), and the box filter that turns a tile's sample colours into pixels.
#pragma once

#include <cstdint>
#include <vector>

#include "shadelab/image.h"
#include "tile/hits.h"
#include "tile/tiles.h"

namespace shadelab {

// Averages each pixel's samples in `colours` (tile layout) into `image`.
void resolve_tile(const Tile& tile, int spp, const TileColours& colours, Image& image);

// Copies each sample's prim (kMiss for none) into prims[image_sample_index(…)].
void record_prims(const Tile& tile, int width, int spp, const TileHits& hits,
                  std::uint32_t* prims);

// One sample's colour and how near the eye its hit is, for compositing the images of parts of a
// scene (`render --distribute objects`): `nearness` is minus the hit's view depth (every core
// gives hits.depth as view depth), −∞ for a miss, whose colour is the background.
struct DepthSample {
  float nearness, r, g, b;
};

// Composites n samples of `front` onto `back`: each of `back` becomes the nearer of the two, and
// `front`'s when they are as near. Associative: processes composite in rank order (the lower
// rank in front), so that a tie goes to the lower rank however the reduction is grouped.
void composite_nearer(const DepthSample* front, DepthSample* back, std::size_t n);

// Every sample of a frame with its nearness, tile by tile: tile i (row-major over the image's
// tiles) holds its samples from i · tile_size² · spp on, in the tile layout (tiles.h).
struct SampleFilm {
  int width = 0, height = 0, tile_size = 0, spp = 1;
  std::vector<DepthSample> samples;

  void reset(int width, int height, int tile_size, int spp);  // every sample a miss
  std::size_t first(const Tile& tile) const;  // where the tile's samples start
  // Keeps a shaded tile.
  void keep(const Tile& tile, const TileHits& hits, const TileColours& colours);
};

// The framebuffer and each thread's SampleBuffer. reserve() sizes them before the frame — the
// framebuffer first touched by the threads in parallel (in huge pages where the kernel gives
// them), each thread's scratch by that thread, OpenMP's threads started — so that a still's timed
// frame is a steady-state frame. It does nothing when the sizes already match.
struct FrameBuffers {
  Image image;
  std::vector<SampleBuffer> scratch;  // per thread

  // `surfaces`: the scratch has the reference's arrays too; `shadow_lights`: that many
  // visibility arrays.
  void reserve(int width, int height, std::size_t tile_samples, int threads,
               bool surfaces = false, int shadow_lights = 0);
};

}  // namespace shadelab
