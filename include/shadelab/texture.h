// Base-colour textures: a decoded image sampled at texture coordinates.
#pragma once

#include <cmath>
#include <vector>

#include <glm/glm.hpp>

namespace shadelab {

// Linear RGB texels, row 0 at the top of the image. Texture coordinates are the files' (OBJ's,
// and glTF's as Assimp gives them): u to the right, v up, (0, 0) the image's bottom-left corner;
// both wrap (repeat). Sampling is bilinear between texel centres.
struct Texture {
  int width = 0, height = 0;
  std::vector<glm::vec3> texels;

  glm::vec3 sample(float u, float v) const {
    const float x = (u - std::floor(u)) * float(width) - 0.5f;
    const float y = (1.f - (v - std::floor(v))) * float(height) - 0.5f;
    const float fx = std::floor(x), fy = std::floor(y);
    const float ax = x - fx, ay = y - fy;
    const auto wrap = [](int i, int n) { return ((i % n) + n) % n; };
    const int x0 = wrap(int(fx), width), x1 = wrap(int(fx) + 1, width);
    const int y0 = wrap(int(fy), height), y1 = wrap(int(fy) + 1, height);
    const auto at = [&](int i, int j) { return texels[std::size_t(j) * width + i]; };
    return (1.f - ay) * ((1.f - ax) * at(x0, y0) + ax * at(x1, y0)) +
           ay * ((1.f - ax) * at(x0, y1) + ax * at(x1, y1));
  }
};

}  // namespace shadelab
