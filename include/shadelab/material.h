// A surface's coefficients in the Phong illumination model (docs/DESIGN.md).
#pragma once

#include <glm/glm.hpp>

namespace shadelab {

struct Material {
  glm::vec3 ka{0.8f};  // ambient reflectance, per channel
  glm::vec3 kd{0.8f};  // diffuse reflectance
  glm::vec3 ks{0.2f};  // specular reflectance
  float ns = 32.f;     // specular exponent n_s >= 0
  // Its base-colour texture, into PreparedScene::textures (-1: none): the texel replaces ka and
  // kd where the surface is shaded.
  int texture = -1;
};

}  // namespace shadelab
