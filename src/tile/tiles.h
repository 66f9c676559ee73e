// Tiles, where their samples sit, and the schedule every frame uses.
//
// Pixel (x, y) has spp = k² samples, sample s = j·k + i at image position
// (x + (i + 0.5)/k, y + (j + 0.5)/k). A tile's samples are stored in sample planes: plane s holds
// sample s of every pixel of the tile, row-major (tile_sample_index) — so that a row of pixels,
// one sample each, is contiguous, as a packet of rays or a span of a scanline writes it.
// Every pixel depends only on its own samples, so any thread count gives the same bytes.
#pragma once

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <stdexcept>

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

// Denormals flushed to zero in this thread (Embree's advice; the shading core's pow relies on it).
void enable_flush_to_zero();
// The same in a parallel region, and on the thread that started the region (its master) for the
// guard's life only: its mode before is given back after, so that a program calling the library
// (the Python module, another C++ program) keeps its own arithmetic. OpenMP's own threads keep
// the mode, as they always did.
class FlushToZero {
 public:
  FlushToZero();
  ~FlushToZero();
  FlushToZero(const FlushToZero&) = delete;
  FlushToZero& operator=(const FlushToZero&) = delete;

 private:
  unsigned saved_;
  bool master_;
};
// Orders this thread's non-temporal stores (resolve_tile's, film.h) before what follows: a
// frame's last act in each thread, so that the image is whole when the frame returns.
void fence_streaming_stores();

// 0 → all hardware threads.
int resolve_threads(int requested);

// For its lifetime, OpenMP's parallel regions started from this thread without a num_threads
// clause use `threads` threads (0: all): how a stage such as prepare() obeys --threads.
class ScopedThreads {
 public:
  explicit ScopedThreads(int threads);
  ~ScopedThreads();
  ScopedThreads(const ScopedThreads&) = delete;
  ScopedThreads& operator=(const ScopedThreads&) = delete;

 private:
  int previous_;
};

// A frame stopped from outside: by a program that embeds the library (the Python module, on
// Ctrl-C) and sets a check. The check is asked by the thread that started the frame, between its
// tiles; once it says stop, no tile is begun, and the schedule throws Cancelled when every
// thread is out of it (nothing leaves an OpenMP region half-done).
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("the frame was cancelled") {}
};
using CancelCheck = bool (*)();
void set_cancel_check(CancelCheck check);  // nullptr (the default): frames are never stopped
CancelCheck cancel_check();

// The schedule: tiles of tile_size² pixels, handed out dynamically to `threads` threads (FTZ/DAZ
// on). Calls body(tile, thread) for every tile, thread in [0, resolve_threads(threads)); throws
// Cancelled when the cancel check stopped it.
template <class Body>
void for_each_tile(int width, int height, int tile_size, int threads, Body&& body) {
  const int tiles_x = tiles_across(width, tile_size), tiles = int(tile_count(width, height, tile_size));
  const int nthreads = resolve_threads(threads);
  // Tiles are handed out in chunks, ~kChunksPerThread per thread: one atomic per 8×8 tile,
  // contended by two hardware threads, cost ~10 % of a 1080p frame; chunks keep the balance.
  constexpr int kChunksPerThread = 64;
  const int chunk = std::max(1, tiles / (nthreads * kChunksPerThread));
  const CancelCheck check = cancel_check();
  std::atomic<bool> stop{false};
#pragma omp parallel num_threads(nthreads)
  {
    const FlushToZero ftz;
    const int me = omp_get_thread_num();
#pragma omp for schedule(dynamic, chunk) nowait
    for (int t = 0; t < tiles; ++t) {
      if (check) {
        if (me == 0 && check()) stop.store(true, std::memory_order_relaxed);
        if (stop.load(std::memory_order_relaxed)) continue;
      }
      const int tx = t % tiles_x, ty = t / tiles_x;  // the inverse of tile_index
      const Tile tile{tx * tile_size, ty * tile_size, std::min(width, (tx + 1) * tile_size),
                      std::min(height, (ty + 1) * tile_size)};
      body(tile, me);
    }
    fence_streaming_stores();  // once a thread, before the region's closing barrier
  }
  if (stop.load()) throw Cancelled();
}

}  // namespace shadelab
