// Models framed and lit: a scene's bounds in world space, the fitted camera (`[camera] fit`, and
// every model file), and a model file's scene with its two-light rig.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "base/input.h"
#include "scene/objects.h"
#include "shadelab/mesh.h"
#include "shadelab/scene.h"
#include "shadelab/transform.h"

namespace shadelab {

WorldBounds world_bounds(const Object& o) {
  WorldBounds b;
  const glm::dmat4 m = object_to_world(o.transform);
  for (const glm::vec3& p : o.mesh.positions) {
    const glm::dvec3 w(m * glm::dvec4(glm::dvec3(p), 1.0));
    b.lo = glm::min(b.lo, w), b.hi = glm::max(b.hi, w);
  }
  return b;
}

WorldBounds world_bounds(const Scene& scene) {
  WorldBounds b;
  for (const Object& o : scene.objects) b.add(world_bounds(o));
  return b;
}

void fit_camera(Scene& scene) {
  const WorldBounds bounds = world_bounds(scene);
  if (bounds.empty()) return;
  const glm::dvec3 lo = bounds.lo, hi = bounds.hi;
  CameraDesc& c = scene.camera;
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * glm::length(hi - lo), 1e-9 * glm::length(centre) + 1e-30);
  const double tan_y = std::tan(c.fov_y_deg * 3.14159265358979323846 / 360.0);
  const double aspect = double(scene.image.width) / double(scene.image.height);
  const double half = std::atan(std::min(tan_y, aspect * tan_y));
  const glm::dvec3 direction = glm::normalize(c.eye - c.look_at);
  c.look_at = centre;
  c.eye = centre + direction * (radius / std::sin(half));
}

bool is_model_file(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  for (const char* e : {".obj", ".ply", ".stl", ".off", ".gltf", ".glb"})
    if (ext == e) return true;
  return false;
}

Scene model_scene(const std::filesystem::path& path) {
  Scene scene;
  scene.name = path.string();
  Object o;
  o.label = fmt::format("objects[0] ({})", path.filename().string());
  o.where = path.string();
  o.mesh = load_mesh(path);
  o.normals = auto_normals(o.mesh, true);
  o.triangles = double(o.mesh.triangle_count());
  scene.warnings = o.mesh.warnings;
  scene.objects.push_back(std::move(o));
  CameraDesc& c = scene.camera;
  c.look_at = glm::dvec3(0.0);
  c.eye = glm::dvec3(0.4, 0.3, 1.0);
  c.fit = true;
  fit_camera(scene);
  // The rig, in the camera's frame: right, up and back (towards the eye).
  const glm::dvec3 back = glm::normalize(c.eye - c.look_at);
  const glm::dvec3 right = glm::normalize(glm::cross(c.up, back));
  const glm::dvec3 up = glm::cross(back, right);
  const double distance = glm::length(c.eye - c.look_at);
  LightDesc key, fill;
  key.position = c.eye + distance * glm::normalize(0.8 * up - 0.6 * right);
  key.intensity = glm::vec3(0.75f);
  fill.position = c.eye + distance * glm::normalize(0.8 * right - 0.2 * up);
  fill.intensity = glm::vec3(0.3f);
  scene.lights = {key, fill};
  return scene;
}

}  // namespace shadelab
