// The frame loop both cores share: tiles scheduled dynamically over threads, each core filling
// a tile's hits, the shading core colouring them, and each pixel's samples box-filtered.
//
// A tile's samples are stored pixel by pixel, row-major in the tile, and within a pixel by
// sample s = j·k + i at image position (x + (i + 0.5)/k, y + (j + 0.5)/k), spp = k².
// Every pixel depends only on its own samples, so any thread count gives the same bytes.
#pragma once

#include <omp.h>

#include <cmath>
#include <utility>
#include <vector>

#include "shadelab/image.h"
#include "shadelab/progress.h"
#include "shadelab/shading.h"

namespace shadelab {

struct Tile {
  int x0, y0, x1, y1;  // pixels [x0, x1) × [y0, y1)
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

// Sub-pixel offsets of sample s at spp = k·k.
inline int samples_per_side(int spp) {
  return int(std::lround(std::sqrt(double(spp))));
}
inline float sample_offset(int i, int k) {
  return (float(i) + 0.5f) / float(k);
}

inline std::size_t tile_count(int width, int height, int tile_size) {
  return std::size_t((width + tile_size - 1) / tile_size) * ((height + tile_size - 1) / tile_size);
}

// Denormals flushed to zero in this thread (Embree's advice; the shading core's pow relies on it).
void enable_flush_to_zero();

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

// Averages each pixel's samples in `colours` into `image`.
void resolve_tile(const Tile& tile, int spp, const glm::vec3* colours, Image& image);

// Where sample s of pixel (x, y) sits in a whole-image array of samples.
inline std::size_t image_sample_index(int width, int spp, int x, int y, int s) {
  return (std::size_t(y) * width + x) * spp + s;
}

// Copies each sample's triangle (Hit::kMiss for none) into prims[image_sample_index(…)].
void record_prims(const Tile& tile, int width, int spp, const Hit* hits, std::uint32_t* prims);

// What a frame loop keeps from frame to frame: the framebuffer and each thread's scratch of one
// tile's hits and colours. prepare() sizes them before the frame — the framebuffer first touched
// by the threads in parallel (in huge pages where the kernel gives them), each thread's scratch
// by that thread, OpenMP's threads started — so that a still's timed frame is a steady-state
// frame. It does nothing when the sizes already match.
struct FrameBuffers {
  Image image;
  std::vector<std::vector<Hit>> hits;  // per thread
  std::vector<std::vector<glm::vec3>> colours;

  // Returns true when it allocated.
  bool prepare(int width, int height, std::size_t tile_capacity, int threads);
};

// The tile schedule every frame uses: tiles of tile_size² pixels, handed out dynamically to
// `threads` threads (FTZ/DAZ on), thread t using buffers.hits[t] and buffers.colours[t] (sized by
// FrameBuffers::prepare). Calls body(tile, hits, colours) for every tile.
template <class Body>
void for_each_tile(int width, int height, int tile_size, int threads, FrameBuffers& buffers,
                   Body&& body) {
  const int tiles_x = (width + tile_size - 1) / tile_size,
            tiles_y = (height + tile_size - 1) / tile_size;
  const int tiles = tiles_x * tiles_y;
  const int nthreads = resolve_threads(threads);
  // Tiles are handed out in chunks, ~kChunksPerThread per thread: one atomic per 8×8 tile,
  // contended by both cores, cost ~10 % of a 1080p frame; chunks keep the balance.
  constexpr int kChunksPerThread = 64;
  const int chunk = std::max(1, tiles / (nthreads * kChunksPerThread));
#pragma omp parallel num_threads(nthreads)
  {
    enable_flush_to_zero();
    const std::size_t me = std::size_t(omp_get_thread_num());
    Hit* hits = buffers.hits[me].data();
    glm::vec3* colours = buffers.colours[me].data();
#pragma omp for schedule(dynamic, chunk)
    for (int t = 0; t < tiles; ++t) {
      const int tx = t % tiles_x, ty = t / tiles_x;
      const Tile tile{tx * tile_size, ty * tile_size, std::min(width, (tx + 1) * tile_size),
                      std::min(height, (ty + 1) * tile_size)};
      body(tile, hits, colours);
    }
  }
}

// The same with scratch of `capacity` hits and colours a thread, made for this one call.
template <class Body>
void for_each_tile(int width, int height, int tile_size, int threads, std::size_t capacity,
                   Body&& body) {
  FrameBuffers scratch;
  scratch.prepare(0, 0, capacity, threads);
  for_each_tile(width, height, tile_size, threads, scratch, std::forward<Body>(body));
}

// Runs trace(tile, hits) for every tile of the image and everything after it: the shading
// core, the box filter. `trace` must fill hits[0 … tile pixels · spp) in the layout above.
// With `prims`, also records which triangle every sample saw (W·H·spp entries), for comparing
// the cores' visibility. Renders into buffers.image; buffers are prepared first if their sizes
// do not match (a still prepares them outside its timed frame: FrameRenderer).
template <class TraceTile>
void render_tiles(const PreparedScene& ps, int tile_size, int threads, Progress& progress,
                  FrameBuffers& buffers, TraceTile&& trace, std::uint32_t* prims = nullptr) {
  const int w = ps.camera.width, h = ps.camera.height;
  buffers.prepare(w, h, std::size_t(tile_size) * tile_size * ps.spp, threads);
  Image& image = buffers.image;
  for_each_tile(w, h, tile_size, threads, buffers,
                [&](const Tile& tile, Hit* hits, glm::vec3* colours) {
                  const std::size_t n = std::size_t(tile.width()) * tile.height() * ps.spp;
                  trace(tile, hits);
                  if (prims) record_prims(tile, w, ps.spp, hits, prims);
                  shade_samples(ps, hits, n, colours);
                  resolve_tile(tile, ps.spp, colours, image);
                  progress.tick();
                });
  progress.done();
}

}  // namespace shadelab
