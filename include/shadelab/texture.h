// Base-colour textures: a decoded image sampled at texture coordinates.
#pragma once

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/allocator.h"

namespace shadelab {

// A texture may keep at most this many samples (width × height × its channels kept), and a
// scene's textures at most this many bytes together: both checked from a file's header, before
// its texels are allocated.
inline constexpr std::uint64_t kMaxTextureSamples = std::uint64_t(1) << 30;
inline constexpr std::uint64_t kMaxSceneTextureBytes = std::uint64_t(4) << 30;

// The bytes the textures decoded so far keep, against the scene's limit. Textures decoded at
// once on several threads (each with its own budget, counting its own bytes in `used`) share
// one count of their bytes together, `shared`, which a texture must fit beside before its texels
// are allocated; with it, `limit` bounds the shared count.
struct TextureBudget {
  std::uint64_t used = 0;
  std::uint64_t limit = kMaxSceneTextureBytes;
  std::atomic<std::uint64_t>* shared = nullptr;
};

// A texture keeps its file's codes and decodes a texel to linear RGB when it is read: an 8-bit
// file costs a byte a channel (a 10000² RGB image 300 MB, not the 1.2 GB of float RGB), a 16-bit
// file two, through a table of every code's linear value (sRGB-decoded unless the file said it
// is linear). Float files (EXR, HDR) keep linear floats. Grey files keep one channel, read as
// grey; alpha is not kept (a base colour is not premultiplied).
//
// Row 0 is the top of the image. Texture coordinates are the files' (OBJ's, and glTF's as
// Assimp gives them): u to the right, v up, (0, 0) the image's bottom-left corner; both wrap
// (repeat). Sampling is bilinear between texel centres.
struct Texture {
  int width = 0, height = 0;
  int channels = 3;                  // 1 (grey) or 3 (RGB), in every storage
  // One of the three holds the texels, row-major from the top, `channels` a texel. Sized
  // without a value: the decoder's rows are the first to touch the pages, so a file that claims
  // more rows than it holds costs only the rows it has.
  AlignedVector<std::uint8_t> codes8;    // 8-bit files
  AlignedVector<std::uint16_t> codes16;  // 16-bit files
  AlignedVector<float> values;           // float files, linear
  const float* decode = nullptr;       // code → linear: 256 entries (8-bit) or 65536 (16-bit)

  // A texture of linear RGB values, row-major from the top.
  static Texture from_linear(int width, int height, const std::vector<glm::vec3>& rgb) {
    Texture t;
    t.width = width, t.height = height;
    for (const glm::vec3& c : rgb) t.values.insert(t.values.end(), {c.x, c.y, c.z});
    return t;
  }

  // The bytes the texels take.
  std::size_t bytes() const {
    return codes8.size() + 2 * codes16.size() + sizeof(float) * values.size();
  }

  glm::vec3 texel(int i, int j) const {
    const std::size_t at = (std::size_t(j) * std::size_t(width) + std::size_t(i)) * channels;
    if (channels == 1) {
      const float g = !codes8.empty()    ? decode[codes8[at]]
                      : !codes16.empty() ? decode[codes16[at]]
                                         : values[at];
      return glm::vec3(g);
    }
    if (!codes8.empty()) return {decode[codes8[at]], decode[codes8[at + 1]], decode[codes8[at + 2]]};
    if (!codes16.empty())
      return {decode[codes16[at]], decode[codes16[at + 1]], decode[codes16[at + 2]]};
    return {values[at], values[at + 1], values[at + 2]};
  }

  // a · b + c, fused where the CPU has FMA. The texture's sums are written with it so that a
  // lane loop over many samples (the shading core's) gives the floats sample() gives: GCC fuses
  // a sum's products (-ffp-contract=fast) by the order of its statements, which vectorising
  // changes.
  static float mul_add(float a, float b, float c) {
#if defined(__FMA__)
    return std::fma(a, b, c);
#else
    return a * b + c;
#endif
  }

  // Where texture coordinates (u, v) fall: the four texels round them, (x0, y0) … (x1, y1), and
  // the weights of x1 and y1. Both wrap.
  struct Footprint {
    int x0, x1, y0, y1;
    float ax, ay;
  };
  Footprint footprint(float u, float v) const {
    const float x = mul_add(u - std::floor(u), float(width), -0.5f);
    const float y = mul_add(1.f - (v - std::floor(v)), float(height), -0.5f);
    const float fx = std::floor(x), fy = std::floor(y);
    // u − ⌊u⌋ and v − ⌊v⌋ lie in [0, 1], so fx is in [−1, width − 1] and fy likewise: each
    // neighbour wraps by at most one period (a compare, not the two divisions of a modulo).
    const int ix = int(fx), iy = int(fy);
    return {ix < 0 ? ix + width : ix, ix + 1 >= width ? ix + 1 - width : ix + 1,
            iy < 0 ? iy + height : iy, iy + 1 >= height ? iy + 1 - height : iy + 1, x - fx, y - fy};
  }
  // Bilinear between one channel's four texels.
  static float blend(float ax, float ay, float t00, float t10, float t01, float t11) {
    return mul_add(ay, mul_add(ax, t11, (1.f - ax) * t01), (1.f - ay) * mul_add(ax, t10, (1.f - ax) * t00));
  }

  glm::vec3 sample(float u, float v) const {
    const Footprint f = footprint(u, v);
    const glm::vec3 t00 = texel(f.x0, f.y0), t10 = texel(f.x1, f.y0), t01 = texel(f.x0, f.y1),
                    t11 = texel(f.x1, f.y1);
    return {blend(f.ax, f.ay, t00.x, t10.x, t01.x, t11.x), blend(f.ax, f.ay, t00.y, t10.y, t01.y, t11.y),
            blend(f.ax, f.ay, t00.z, t10.z, t01.z, t11.z)};
  }
};

}  // namespace shadelab
