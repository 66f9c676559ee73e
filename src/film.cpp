#include "shadelab/film.h"

#include <omp.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <cstring>

namespace shadelab {

void enable_flush_to_zero() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

int resolve_threads(int requested) {
  return requested > 0 ? requested : omp_get_num_procs();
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
