// The shading core: the Phong illumination model of the course notes, and the one function both
// cores hand their hits to. Neither core shades by itself; this header includes neither core.
//
//   I = ka·Ia + Σ_l f_l · I_l · ( kd·max(N·L, 0) + [N·L > 0] · ks·max(R·V, 0)^ns )
//   R = 2(N·L)N − L  (specular "phong"),  or  max(N·H, 0)^ns, H = normalize(L + V)  ("blinn")
//   f_l = min(1, 1/(c0 + c1·d + c2·d²)) for a point light at distance d; 1 for a directional one
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/camera.h"
#include "shadelab/material.h"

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
};

struct Lighting {
  glm::vec3 ambient{0.1f};  // Ia
  std::vector<Light> lights;
  SpecularModel specular = SpecularModel::Phong;
  bool two_sided = true;  // a face seen from behind is lit with −N
};

// The model at camera-relative point P (the eye is the origin, so V = −P/|P|) with unit normal N.
glm::vec3 illuminate(const Material& m, const Lighting& lighting, const glm::vec3& P,
                     const glm::vec3& N);

// What a core found at one sample: the triangle and the barycentrics of the point on it
// (P = (1 − b1 − b2)·v0 + b1·v1 + b2·v2, perspective-correct), and its view depth.
struct Hit {
  static constexpr std::uint32_t kMiss = std::numeric_limits<std::uint32_t>::max();
  std::uint32_t prim = kMiss;
  float b1 = 0.f, b2 = 0.f;
  float depth = 0.f;
};

// A scene ready for both cores and the shading core: geometry camera-relative in one triangle
// list, and only what the shading mode needs precomputed (see prepare.h).
struct PreparedScene {
  ShadingMode mode = ShadingMode::Phong;
  Lighting lighting;
  CameraFrame camera;
  glm::vec3 background{0.f};
  int spp = 1;  // samples per pixel, a square k²

  std::vector<glm::vec3> positions;   // camera-relative
  std::vector<glm::uvec3> triangles;  // into positions
  std::vector<Material> materials;
  std::vector<std::uint32_t> material_of;  // per triangle

  std::vector<glm::vec3> face_colour;  // flat: the model at each centroid, face normal
  // Gouraud and Phong: per triangle, the three shading vertices (a vertex split by a crease or
  // a file normal is several shading vertices).
  std::vector<glm::uvec3> shade_corners;
  std::vector<glm::vec3> vertex_normals;      // Phong
  std::vector<glm::vec3> vertex_colour;       // Gouraud: the model at each shading vertex
  std::vector<glm::vec3> vertex_colour_back;  // Gouraud, two-sided: with −N, where needed
  std::vector<std::uint8_t>
      back_facing;  // Gouraud and Phong, two-sided: the face is seen from behind

  std::size_t objects = 0;
  std::vector<std::uint32_t> object_first;  // per object, its first triangle; one more at the end
  std::size_t degenerate = 0;  // triangles dropped as zero-area (in the files or after transform)

  std::size_t triangle_count() const { return triangles.size(); }
};

// The unit geometric normal of triangle `prim` (counter-clockwise front).
glm::vec3 face_normal(const PreparedScene& ps, std::uint32_t prim);

// Colours for n hits: the one shading path of both cores. Misses get the background.
void shade_samples(const PreparedScene& ps, const Hit* hits, std::size_t n, glm::vec3* out);

}  // namespace shadelab
