// What lights a scene, as the shading core takes it: the shading modes, the specular models and
// the lights relative to the eye (prepare.h's PreparedScene::lighting). The model itself is the
// shading core's (src/shading/shading.h).
#pragma once

#include <vector>

#include <glm/glm.hpp>

namespace shadelab {

enum class ShadingMode { Flat, Gouraud, Phong };
enum class SpecularModel { Phong, Blinn };

// A light as the shading core sees it: camera-relative, in float.
struct Light {
  bool directional = false;
  glm::vec3 position{0.f};  // point light
  glm::vec3 to_light{0.f};  // directional light: unit vector towards the light
  glm::vec3 intensity{1.f};
  glm::vec3 attenuation{1.f, 0.f, 0.f};  // c0, c1, c2
  // Casts shadows: its diffuse and specular terms are multiplied by the sample's visibility of
  // it (TileHits::shadow, the shadow_index-th array), which the core fills.
  bool shadows = false;
  int shadow_index = -1;  // among the shadowing lights, in order; -1: casts none
};

// The most lights that may cast shadows in one scene.
constexpr int kMaxShadowLights = 8;

struct Lighting {
  glm::vec3 ambient{0.1f};  // Ia
  std::vector<Light> lights;
  SpecularModel specular = SpecularModel::Phong;
  bool two_sided = true;  // a face seen from behind is lit with −N
  int shadow_lights = 0;  // how many lights cast shadows
};

}  // namespace shadelab
