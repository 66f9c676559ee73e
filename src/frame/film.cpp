#include "frame/film.h"

#include <omp.h>
#include <immintrin.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>

namespace shadelab {

void FrameBuffers::reserve(int width, int height, std::size_t tile_samples, int threads,
                           bool surfaces, int shadow_lights) {
  const std::size_t nthreads = std::size_t(resolve_threads(threads));
  const bool image_fits = image.width == width && image.height == height;
  const bool scratch_fits =
      scratch.size() == nthreads && std::all_of(scratch.begin(), scratch.end(), [&](const auto& b) {
        return b.capacity() >= tile_samples && (!surfaces || b.has_surfaces()) &&
               b.shadow_lights() == shadow_lights;
      });
  if (image_fits && scratch_fits) return;
  if (!image_fits) {
    image = Image::uninitialized(width, height);
    // Huge pages: a 1080p float framebuffer is 6,075 small pages to fault in, 12 huge ones.
    const std::size_t bytes = image.pixels.size() * sizeof(glm::vec3);
    constexpr std::size_t kHuge = std::size_t(2) << 20;
    if (bytes >= 2 * kHuge) {
      const auto begin = reinterpret_cast<std::uintptr_t>(image.pixels.data());
      const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
      const std::uintptr_t last = (begin + bytes) & ~(kHuge - 1);
      if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
    }
  }
  scratch.resize(nthreads);
  glm::vec3* pixels = image.pixels.data();
  const std::ptrdiff_t rows = image_fits ? 0 : height;
  const std::size_t row = std::size_t(width);
  // Each thread's scratch sized by that thread (first touched where it is used), then the
  // framebuffer first touched by the threads in parallel.
  parallel_team(int(nthreads), [&](int me, int) {
    SampleBuffer& mine = scratch[std::size_t(me)];
    if (mine.capacity() < tile_samples || (surfaces && !mine.has_surfaces()) ||
        mine.shadow_lights() != shadow_lights)
      mine.resize(tile_samples, surfaces, shadow_lights);
  });
  parallel_for(int(nthreads), rows, [&](std::ptrdiff_t y) {
    std::fill(pixels + std::size_t(y) * row, pixels + std::size_t(y + 1) * row, glm::vec3(0.f));
  });
}

void record_prims(const Tile& tile, int width, int spp, const TileHits& hits,
                  std::uint32_t* prims) {
  for (int s = 0; s < spp; ++s)
    for (int y = tile.y0; y < tile.y1; ++y)
      for (int x = tile.x0; x < tile.x1; ++x)
        prims[image_sample_index(width, spp, x, y, s)] = hits.prim[tile_sample_index(tile, x, y, s)];
}

namespace {

// Copies n floats from a tile's row buffer to the framebuffer. The framebuffer is written once a
// frame and not read again until the frame is done, and a frame's is larger than the caches: its
// whole cache lines are written with non-temporal stores, which do not first read the line from
// memory (a plain store's read-for-ownership doubles the traffic). Plain stores do the ends.
void write_row(float* __restrict out, const float* __restrict in, std::size_t n) {
  std::size_t i = 0;
#if defined(__AVX512F__) || defined(__AVX__)
#if defined(__AVX512F__)
  constexpr std::size_t kWidth = 16;
#else
  constexpr std::size_t kWidth = 8;
#endif
  const std::size_t misaligned = reinterpret_cast<std::uintptr_t>(out) % 64 / sizeof(float);
  const std::size_t head = std::min(n, misaligned ? 16 - misaligned : 0);
  for (; i < head; ++i) out[i] = in[i];
  for (; i + kWidth <= n; i += kWidth) {
#if defined(__AVX512F__)
    _mm512_stream_ps(out + i, _mm512_loadu_ps(in + i));
#else
    _mm256_stream_ps(out + i, _mm256_loadu_ps(in + i));
#endif
  }
#endif
  for (; i < n; ++i) out[i] = in[i];
}

}  // namespace

void resolve_tile(const Tile& tile, int spp, const TileColours& colours, Image& image) {
  const std::size_t plane = tile.pixels(), row = std::size_t(tile.width());
  const float inv = 1.f / float(spp);
  constexpr std::size_t kChunk = 64;
  alignas(64) float r[kChunk], g[kChunk], b[kChunk], rgb[3 * kChunk];
  for (int y = tile.y0; y < tile.y1; ++y)
    for (std::size_t x0 = 0; x0 < row; x0 += kChunk) {
      const std::size_t w = std::min(kChunk, row - x0);
      const std::size_t first = std::size_t(y - tile.y0) * row + x0;
      if (spp == 1) {  // one sample a pixel: the plane interleaved as it is
#pragma omp simd
        for (std::size_t x = 0; x < w; ++x)
          rgb[3 * x] = colours.r[first + x], rgb[3 * x + 1] = colours.g[first + x],
                  rgb[3 * x + 2] = colours.b[first + x];
        write_row(&image.at(tile.x0 + int(x0), y).x, rgb, 3 * w);
        continue;
      }
      // The sample planes summed in vector loops, then averaged and interleaved into RGB.
#pragma omp simd
      for (std::size_t x = 0; x < w; ++x)
        r[x] = colours.r[first + x], g[x] = colours.g[first + x], b[x] = colours.b[first + x];
      for (int s = 1; s < spp; ++s) {
        const std::size_t at = first + std::size_t(s) * plane;
#pragma omp simd
        for (std::size_t x = 0; x < w; ++x)
          r[x] += colours.r[at + x], g[x] += colours.g[at + x], b[x] += colours.b[at + x];
      }
#pragma omp simd
      for (std::size_t x = 0; x < w; ++x)
        rgb[3 * x] = r[x] * inv, rgb[3 * x + 1] = g[x] * inv, rgb[3 * x + 2] = b[x] * inv;
      write_row(&image.at(tile.x0 + int(x0), y).x, rgb, 3 * w);
    }
}

void SampleFilm::reset(int w, int h, int ts, int samples_per_pixel) {
  width = w, height = h, tile_size = ts, spp = samples_per_pixel;
  const std::size_t n = tile_count(w, h, ts) * std::size_t(ts) * ts * std::size_t(spp);
  const float far = -std::numeric_limits<float>::infinity();
  samples.assign(n, DepthSample{far, 0.f, 0.f, 0.f});
}

std::size_t SampleFilm::first(const Tile& tile) const {
  return tile_index(tile, width, tile_size) * std::size_t(tile_size) * tile_size * std::size_t(spp);
}

void SampleFilm::keep(const Tile& tile, const TileHits& hits, const TileColours& colours) {
  DepthSample* out = samples.data() + first(tile);
  const std::size_t n = tile.pixels() * std::size_t(spp);
  const float miss = -std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const float nearness = hits.prim[i] == kMiss ? miss : -hits.depth[i];
    out[i] = {nearness, colours.r[i], colours.g[i], colours.b[i]};
  }
}

void composite_nearer(const DepthSample* front, DepthSample* back, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    if (front[i].nearness >= back[i].nearness) back[i] = front[i];
}

}  // namespace shadelab
