// The scene as a user describes it (TOML, see README "Scene format"), loaded and validated.
// Geometry is kept in object space with its transform; prepare() makes it camera-relative.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/camera.h"
#include "shadelab/material.h"
#include "shadelab/mesh.h"
#include "shadelab/normals.h"
#include "shadelab/shading.h"
#include "shadelab/shapes.h"
#include "shadelab/transform.h"

namespace shadelab {

enum class Core { Raycast, Scanline, Reference };  // reference: the true surfaces (reference.h)
enum class Interp { Perspective, Screen };         // scanline core: attribute interpolation
// The ray-cast core's BVH: Embree's build quality, or auto (raycast.h: chosen from the work).
enum class BvhQuality { Auto, Low, Medium, High };

struct RenderSettings {
  Core core = Core::Raycast;
  ShadingMode shading = ShadingMode::Phong;
  SpecularModel specular = SpecularModel::Phong;
  Interp interp = Interp::Perspective;
  BvhQuality bvh_quality = BvhQuality::Auto;
  bool two_sided = true;
  int spp = 1;      // a square k², at most kMaxSpp
  int threads = 0;  // 0: all cores
};

struct ImageSettings {
  int width = 1280, height = 720;
  glm::vec3 background{0.f};
};

struct LightDesc {
  bool directional = false;
  glm::dvec3 position{0.0, 5.0, 5.0};
  glm::dvec3 direction{0.0, -1.0, 0.0};  // the direction the light travels
  glm::vec3 intensity{1.f};
  glm::vec3 attenuation{1.f, 0.f, 0.f};
};

// Sets the resolution of the object's analytic shape (set_resolution, shapes.h) and regenerates
// its mesh; a mesh file, terrain or cube is left as it is.
void retessellate(struct Object& object, int t);

struct Object {
  std::string label;  // "objects[0] (models/bunny.off)", for messages and `info`
  AnalyticShape shape;
  Mesh mesh;  // object space
  TransformDesc transform;
  int material = -1;  // into Scene::materials; -1: the mesh's own, else the default
  NormalSource normals = NormalSource::Average;
  double crease_deg = 180.0;
};

struct Scene {
  std::string name;  // the file, or "<default>"
  glm::vec3 ambient{0.1f};
  CameraDesc camera;
  ImageSettings image;
  RenderSettings render;
  std::vector<std::string> material_names;
  std::vector<Material> materials;
  std::vector<LightDesc> lights;
  std::vector<Object> objects;

  std::size_t triangle_count() const;
};

constexpr int kMaxImageSide = 16384;
constexpr int kMaxSpp = 256;
// Why an spp value is refused, or nullptr.
const char* spp_problem(long long spp);

// Reads and validates a scene file; mesh paths are relative to it. Throws InputError with
// "file:line:column: what" on any defect.
Scene load_scene(const std::filesystem::path& path);
// What a scene may ask for beyond its files: the shapes it generates, together (the fuzz
// targets lower it).
struct SceneLimits {
  double max_generated_triangles = 64.0 * 1024 * 1024;
};
// The same from text; `name` is used in messages, `base` resolves mesh paths.
Scene parse_scene(const std::string& text, const std::string& name,
                  const std::filesystem::path& base, const SceneLimits& limits = {});
// The built-in default scene (scenes/default.toml, compiled in).
Scene default_scene();

}  // namespace shadelab
