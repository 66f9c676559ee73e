// What a core hands the shading core: one tile's hits, as structure of arrays in the tile's
// sample layout (tiles.h), and the colours the shading core gives back, laid out alike.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <new>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/allocator.h"

namespace shadelab {

// The shading core reads this many samples at a time (one AVX-512 vector of floats); every
// array below has room for whole blocks of them.
constexpr int kLanes = 16;

inline std::size_t round_up_to_lanes(std::size_t n) {
  return (n + kLanes - 1) / kLanes * kLanes;
}

// One sample's hit as a value: the triangle (kMiss: none), the barycentrics of the point on it
// (P = (1 − b1 − b2)·v0 + b1·v1 + b2·v2, perspective-correct) and its view depth.
struct Hit {
  static constexpr std::uint32_t kMiss = std::numeric_limits<std::uint32_t>::max();
  std::uint32_t prim = kMiss;
  float b1 = 0.f, b2 = 0.f;
  float depth = 0.f;
};
constexpr std::uint32_t kMiss = Hit::kMiss;

// A tile's hits. The triangle cores fill prim, b1, b2 and depth; a miss with kMiss, b1 = b2 = 0
// and depth ∞, whatever the buffer held before. A core that sees true surfaces
// (the reference) fills prim with the object it hit, depth, and point, normal and material:
// the camera-relative point, its exact unit normal on the side seen, and the material to
// shade it with; the triangle cores leave those null.
struct TileHits {
  std::uint32_t* prim = nullptr;
  float* b1 = nullptr;
  float* b2 = nullptr;
  float* depth = nullptr;
  glm::vec3* point = nullptr;
  glm::vec3* normal = nullptr;
  std::uint32_t* material = nullptr;
  // Scenes whose lights cast shadows: per shadowing light (Light::shadow_index), each sample's
  // visibility of it in [0, 1], filled by the core's shadow_tile; null when no light casts.
  float* shadow = nullptr;
  std::size_t shadow_stride = 0;  // samples between one light's array and the next's

  float* visibility(int shadow_index) const { return shadow + std::size_t(shadow_index) * shadow_stride; }

  Hit at(std::size_t i) const { return {prim[i], b1[i], b2[i], depth[i]}; }
  void set(std::size_t i, const Hit& h) {
    prim[i] = h.prim, b1[i] = h.b1, b2[i] = h.b2, depth[i] = h.depth;
  }
};

// The shading core's results for a tile: linear RGB per sample.
struct TileColours {
  float* r = nullptr;
  float* g = nullptr;
  float* b = nullptr;
};

// One thread's scratch for one tile: its hits and its colours, with room for `capacity()`
// samples: whole blocks of kLanes, and one block more, as a block of a span may start at any
// sample (the scanline core's) and read (not change) up to kLanes − 1 samples past it. resize() fills everything, misses and zeros, in the
// calling thread.
class SampleBuffer {
 public:
  // With `shadow_lights` visibility arrays.
  void resize(std::size_t samples, bool surfaces, int shadow_lights = 0);
  std::size_t capacity() const { return prim_.empty() ? 0 : prim_.size() - kLanes; }
  bool has_surfaces() const { return !point_.empty() || capacity() == 0; }
  int shadow_lights() const { return prim_.empty() ? 0 : int(shadow_.size() / prim_.size()); }
  TileHits hits();
  TileColours colours();

 private:
  AlignedVector<std::uint32_t> prim_, material_;
  AlignedVector<float> b1_, b2_, depth_, r_, g_, b_, shadow_;
  AlignedVector<glm::vec3> point_, normal_;
};

}  // namespace shadelab
