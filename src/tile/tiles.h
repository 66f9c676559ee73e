// Tiles, where their samples sit, and the schedule every frame uses (for_each_tile, over
// base/parallel.h's parallel_schedule).
//
// Pixel (x, y) has spp = k² samples, sample s = j·k + i at image position
// (x + (i + 0.5)/k, y + (j + 0.5)/k). A tile's samples are stored in sample planes: plane s holds
// sample s of every pixel of the tile, row-major (tile_sample_index) — so that a row of pixels,
// one sample each, is contiguous, as a packet of rays or a span of a scanline writes it.
// Every pixel depends only on its own samples, so any thread count gives the same bytes.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "base/parallel.h"

namespace shadelab {

struct Tile {
  int x0, y0, x1, y1;  // pixels [x0, x1) × [y0, y1)
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  std::size_t pixels() const { return std::size_t(width()) * height(); }
};

// k for spp = k·k, and the sub-pixel offset of sample column (or row) i.
inline int samples_per_side(int spp) {
  return int(std::lround(std::sqrt(double(spp))));
}
inline float sample_offset(int i, int k) {
  return (float(i) + 0.5f) / float(k);
}

inline int tiles_across(int width, int tile_size) {
  return (width + tile_size - 1) / tile_size;
}
inline std::size_t tile_count(int width, int height, int tile_size) {
  return std::size_t(tiles_across(width, tile_size)) * std::size_t(tiles_across(height, tile_size));
}
// A tile's place in the schedule (for_each_tile): row-major over the image's tiles.
inline std::size_t tile_index(const Tile& tile, int width, int tile_size) {
  return std::size_t(tile.y0 / tile_size) * std::size_t(tiles_across(width, tile_size)) +
         std::size_t(tile.x0 / tile_size);
}

// Where sample s of pixel (x, y) sits in a tile's arrays.
inline std::size_t tile_sample_index(const Tile& tile, int x, int y, int s) {
  return std::size_t(s) * tile.pixels() + std::size_t(y - tile.y0) * tile.width() +
         std::size_t(x - tile.x0);
}

// Where sample s of pixel (x, y) sits in a whole-image array of samples (prims, coverage).
inline std::size_t image_sample_index(int width, int spp, int x, int y, int s) {
  return (std::size_t(y) * width + x) * spp + s;
}

// The schedule (parallel_schedule, base/parallel.h) over the image's tiles, in tile_index order:
// body(tile, thread) for every tile, thread in [0, resolve_threads(threads)).
template <class Body>
void for_each_tile(int width, int height, int tile_size, int threads, Body&& body) {
  const int tiles_x = tiles_across(width, tile_size);
  parallel_schedule(int(tile_count(width, height, tile_size)), threads, [&](int t, int me) {
    const int tx = t % tiles_x, ty = t / tiles_x;  // the inverse of tile_index
    body(Tile{tx * tile_size, ty * tile_size, std::min(width, (tx + 1) * tile_size),
              std::min(height, (ty + 1) * tile_size)},
         me);
  });
}

}  // namespace shadelab
