// prepare(scene) → PreparedScene: transforms every object to world space in double precision,
// stores it relative to the eye in float, and computes only what the shading mode needs:
//   flat     face colours (the model once per triangle, at its centroid, face normal)
//   gouraud  vertex normals, then the model once per shading vertex, given to each corner
//   phong    vertex normals, given to each triangle corner
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/camera.h"
#include "shadelab/material.h"
#include "shadelab/options.h"
#include "shadelab/scene.h"
#include "shadelab/texture.h"

namespace shadelab {

// What lights a scene, as the shading core takes it (PreparedScene::lighting): the lights
// relative to the eye. The model itself is the shading core's (src/shading/shading.h).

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

struct Lighting {
  glm::vec3 ambient{0.1f};  // Ia
  std::vector<Light> lights;
  SpecularModel specular = SpecularModel::Phong;
  bool two_sided = true;  // a face seen from behind is lit with −N
  int shadow_lights = 0;  // how many lights cast shadows
};

// The scanline core's shadow maps (RenderOptions' shadow_* keys).
struct ShadowMapSettings {
  int size = 2048;                      // texels a side of each face
  double bias = 1.0, slope_bias = 1.0;  // in texels of the map at the receiver
  ShadowFilter filter = ShadowFilter::None;
  int pcf = 3;  // k of the k × k filter
  // Each face only where the points the camera can see look it up (false: every face whole,
  // the baseline the tests hold the windows to).
  bool windows = true;
  // With windows, a planar object that nothing lies behind left out of the maps
  // (cores/shadow_casters.h; false: every object casts, as the tests also hold the windows).
  bool leave_out_planes = true;
};

// The maps RenderOptions' shadow_* knobs ask for.
ShadowMapSettings shadow_map_settings(const RenderOptions& options);

// The faces of a light's shadow map: one orthographic for a directional light, a cube's six
// round a point light.
inline int shadow_map_faces(bool directional) { return directional ? 1 : 6; }

// A prepared scene's geometry: camera-relative, in one triangle list, with its materials and
// textures — what every core reads, whatever the shading mode.
struct PreparedGeometry {
  // Camera-relative; with room for one more vertex, so that the ray-cast core's BVH can be
  // built over these arrays in place (RaycastCore).
  std::vector<glm::vec3> positions;
  std::vector<glm::uvec3> triangles;  // into positions
  std::vector<Material> materials;
  std::vector<std::uint32_t> material_of;  // per triangle

  // A scene with textured materials: the textures (Material::texture) and, per triangle corner
  // (3·t + j), its texture coordinates ((0, 0) on untextured objects).
  std::vector<std::shared_ptr<const Texture>> textures;
  std::vector<glm::vec2> corner_uv;

  std::size_t objects = 0;
  std::vector<std::uint32_t> object_first;  // per object, its first triangle; one more at the end
  std::size_t degenerate = 0;  // triangles dropped as zero-area (in the files or after transform)

  std::size_t triangle_count() const { return triangles.size(); }
};

// What the shading mode precomputes over the geometry (prepare): only its own mode's arrays are
// made.
struct ModeCache {
  std::vector<glm::vec3> face_colour;  // flat: the model at each centroid, face normal
  // Flat and Gouraud on a textured material: face_colour / corner_colour are the model with
  // ka = kd = 1 and no specular, and these the specular term alone (0 where untextured), so that
  // a sample's colour is texel · colour + specular: the model with ka = kd = texel.
  std::vector<glm::vec3> face_specular, corner_specular;
  // Gouraud: per triangle, the model at its three corners (3·t + j), with the normal of the
  // side the eye sees (−N for a face seen from behind, two-sided).
  std::vector<glm::vec3> corner_colour;
  // Phong: per triangle, the normals at its three corners (3·t + j: one gather level from the
  // hit, where shading-vertex indices would make two), and the sign the interpolated normal
  // takes: −1 for a face seen from behind (two-sided lighting), else +1.
  // (Gouraud with shadowing lights has them too: its occlusion rays start from the surface they
  // describe.)
  std::vector<glm::vec3> corner_normal;
  std::vector<float> face_sign;
  // Flat and Gouraud with shadowing lights: face_colour / corner_colour hold the ambient and the
  // lights that cast none, and these, per shadowing light (Light::shadow_index), its own term
  // laid out alike (and a textured material's specular part of it), which a sample scales by
  // its visibility of that light.
  std::vector<std::vector<glm::vec3>> shadow_colour, shadow_specular;
  // Flat and Gouraud, per shadowing light, per triangle: 1 where its layer of that light (its
  // face's or a corner's colour or specular part) is not all zero, so that its samples'
  // visibility of the light can matter (shadow_matters).
  std::vector<std::vector<char>> shadow_lit;
};

// A scene ready for the cores and the shading core: the prepared geometry, how it is seen and
// lit, and the shading mode's cache.
struct PreparedScene : PreparedGeometry {
  ShadingMode mode = ShadingMode::Phong;
  Lighting lighting;
  CameraFrame camera;
  glm::vec3 background{0.f};
  int spp = 1;  // samples per pixel, a square k²
  ShadowMapSettings shadow_maps;  // what the scanline core's maps are (lights that cast shadows)

  ModeCache cache;  // the mode's arrays
  // While preparing (Gouraud and Phong), per triangle the three shading vertices (a vertex split
  // by a crease or a file normal is several) and their normals; freed once used.
  std::vector<glm::uvec3> shade_corners;
  std::vector<glm::vec3> vertex_normals;
};

// The most triangles (and vertices) a prepared scene holds: the shading core indexes its
// per-triangle arrays (up to 9 floats a triangle) with 32-bit ints, for 16-lane gathers. Embree
// alone would need ~28 GB for so many.
constexpr std::size_t kMaxTriangles = (std::size_t(1) << 31) / 9;

// Default near distance, as a fraction of the diagonal of the scene's bounds seen from the eye.
constexpr double kNearFraction = 1e-5;

// The camera-relative box of a prepared scene's vertices (empty: lo > hi), and the near distance
// a camera with `near = 0` gets from it: kNearFraction of its diagonal (1 when it is empty).
// Processes that each prepared part of a scene combine their boxes (min, max) to agree on it.
struct Bounds {
  glm::vec3 lo{HUGE_VALF}, hi{-HUGE_VALF};
  Bounds& add(const Bounds& b) { return lo = glm::min(lo, b.lo), hi = glm::max(hi, b.hi), *this; }
};
Bounds bounds_of(const std::vector<glm::vec3>& positions);
double near_distance(const CameraDesc& camera, const Bounds& bounds);

// The sizes of scene float arithmetic renders right in both triangle cores (measured on a
// tetrahedron framed at every power of ten, docs/DESIGN.md): the camera-relative box's diagonal
// and its furthest corner from the eye.
constexpr double kMinSceneSpan = 1e-8, kMaxSceneSpan = 1e11;

// The scene as `options` render it: their mode, specular term, two-sidedness, spp, shadow maps
// and threads (the count its loops use), and scene.image's size and background. Throws RunError
// beyond kMaxTriangles, InputError (naming the scene) for a scene outside
// [kMinSceneSpan, kMaxSceneSpan].
PreparedScene prepare(const Scene& scene, const RenderOptions& options);
// A scene file as its own [render] table renders it.
inline PreparedScene prepare(const SceneFile& file) { return prepare(file.scene, file.render); }
// prepare(), freeing each object's mesh as soon as it is prepared, for a caller that renders
// with the triangle cores only (they read the prepared scene alone): a 4M-triangle scene's
// object-space copy (~110 MB) is gone before the shading mode's arrays are made, where
// preparing would otherwise peak. The objects keep everything but their meshes.
PreparedScene prepare_and_release(Scene& scene, const RenderOptions& options);

// The scene's lights relative to the eye, as the shading core takes them, with the options'
// specular term and sidedness.
Lighting make_lighting(const Scene& scene, const RenderOptions& options);

}  // namespace shadelab
