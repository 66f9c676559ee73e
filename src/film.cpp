#include "shadelab/film.h"

#include <omp.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace shadelab {

void enable_flush_to_zero() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

int resolve_threads(int requested) {
  return requested > 0 ? requested : omp_get_num_procs();
}

ScopedThreads::ScopedThreads(int threads) : previous_(omp_get_max_threads()) {
  omp_set_num_threads(resolve_threads(threads));
}
ScopedThreads::~ScopedThreads() {
  omp_set_num_threads(previous_);
}

bool FrameBuffers::prepare(int width, int height, std::size_t tile_capacity, int threads) {
  const std::size_t nthreads = std::size_t(resolve_threads(threads));
  const bool image_fits = image.width == width && image.height == height;
  const bool scratch_fits = hits.size() == nthreads && colours.size() == nthreads &&
                            std::all_of(hits.begin(), hits.end(),
                                        [&](const auto& h) { return h.size() >= tile_capacity; });
  if (image_fits && scratch_fits) return false;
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
  hits.resize(nthreads);
  colours.resize(nthreads);
  glm::vec3* pixels = image.pixels.data();
  const std::ptrdiff_t rows = image_fits ? 0 : height;
  const std::size_t row = std::size_t(width);
#pragma omp parallel num_threads(int(nthreads))
  {
    const std::size_t me = std::size_t(omp_get_thread_num());
    if (hits[me].size() < tile_capacity) {
      hits[me].assign(tile_capacity, Hit{});
      colours[me].assign(tile_capacity, glm::vec3(0.f));
    }
#pragma omp for schedule(static)
    for (std::ptrdiff_t y = 0; y < rows; ++y)
      std::fill(pixels + std::size_t(y) * row, pixels + std::size_t(y + 1) * row, glm::vec3(0.f));
  }
  return true;
}

void record_prims(const Tile& tile, int width, int spp, const Hit* hits, std::uint32_t* prims) {
  for (int y = tile.y0; y < tile.y1; ++y)
    for (int x = tile.x0; x < tile.x1; ++x) {
      std::uint32_t* out = prims + image_sample_index(width, spp, x, y, 0);
      for (int s = 0; s < spp; ++s) out[s] = hits[s].prim;
      hits += spp;
    }
}

void resolve_tile(const Tile& tile, int spp, const glm::vec3* colours, Image& image) {
  if (spp == 1) {  // one sample a pixel: the tile's rows as they are
    const std::size_t row = std::size_t(tile.width());
    for (int y = tile.y0; y < tile.y1; ++y, colours += row)
      std::memcpy(&image.at(tile.x0, y), colours, row * sizeof(glm::vec3));
    return;
  }
  const float inv = 1.f / float(spp);
  for (int y = tile.y0; y < tile.y1; ++y)
    for (int x = tile.x0; x < tile.x1; ++x) {
      glm::vec3 sum(0.f);
      for (int s = 0; s < spp; ++s) sum += colours[s];
      image.at(x, y) = spp == 1 ? sum : sum * inv;
      colours += spp;
    }
}

}  // namespace shadelab
