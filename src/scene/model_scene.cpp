// Models framed and lit: a scene's bounds in world space, the fitted camera (`[camera] fit`, and
// every model file), and a model file's scene with its two-light rig.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "base/input.h"
#include "scene/objects.h"
#include "shadelab/mesh.h"
#include "shadelab/scene.h"
#include "shadelab/texture.h"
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

namespace {

// The bounds a fitted camera frames: every object's but the ground's.
WorldBounds framed_bounds(const Scene& scene) {
  WorldBounds b;
  for (const Object& o : scene.objects)
    if (!o.ground) b.add(world_bounds(o));
  return b;
}

// The ground (add_ground) under the other objects' box, across the camera's up: its plane
// through the box's lowest corner along up, centred below the box, 8 times the box's
// half-diagonal wide. The plane's +y is turned to up by Rx then Rz.
void place_ground(Scene& scene) {
  const WorldBounds b = framed_bounds(scene);
  if (b.is_empty()) return;
  const glm::dvec3 up = glm::normalize(scene.camera.up);
  const glm::dvec3 centre = 0.5 * (b.lo + b.hi);
  double bottom = HUGE_VAL;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 corner(i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y, i & 4 ? b.hi.z : b.lo.z);
    bottom = std::min(bottom, glm::dot(corner - centre, up));
  }
  const double radius = std::max(0.5 * glm::length(b.hi - b.lo), 1e-30);
  for (Object& o : scene.objects) {
    if (!o.ground) continue;
    o.transform.translate = centre + bottom * up;
    o.transform.rotate_deg = {std::asin(std::clamp(up.z, -1.0, 1.0)) * 180.0 / 3.14159265358979323846,
                              0.0, std::atan2(-up.x, up.y) * 180.0 / 3.14159265358979323846};
    o.transform.scale = glm::dvec3(8.0 * radius);
  }
}

// The orbit's axes for the camera's up: right, up and front, orthonormal.
void orbit_axes(const glm::dvec3& up_in, glm::dvec3& right, glm::dvec3& up, glm::dvec3& front) {
  up = glm::normalize(up_in);
  // Front is the axis a user of f3d or Blender calls front for this up: +z for a y-up model, −y
  // for a z-up one (+y for −z), +z for an x-up one; in general the nearest such axis made
  // orthogonal to up.
  glm::dvec3 f = std::abs(up.z) > std::max(std::abs(up.x), std::abs(up.y))
                     ? glm::dvec3(0.0, up.z > 0 ? -1.0 : 1.0, 0.0)
                     : glm::dvec3(0.0, 0.0, 1.0);
  front = glm::normalize(f - glm::dot(f, up) * up);
  right = glm::cross(up, front);
}

double radians(double degrees) { return degrees * 3.14159265358979323846 / 180.0; }

// The unit direction from the centre to the eye of an orbiting camera.
glm::dvec3 orbit_direction(const CameraDesc& c) {
  glm::dvec3 right, up, front;
  orbit_axes(c.up, right, up, front);
  if (std::isnan(c.azimuth_deg) && std::isnan(c.elevation_deg))
    return glm::normalize(0.4 * right + 0.3 * up + 1.0 * front);  // the model view
  const double a = std::isnan(c.azimuth_deg) ? std::atan2(0.4, 1.0) : radians(c.azimuth_deg);
  const double e = std::isnan(c.elevation_deg) ? std::atan2(0.3, std::hypot(0.4, 1.0))
                                               : radians(c.elevation_deg);
  return glm::normalize(std::cos(e) * (std::sin(a) * right + std::cos(a) * front) +
                        std::sin(e) * up);
}

// The mean linear luminance of a texture's texels, from at most ~2¹⁶ of them (a grid).
// The linear luminance of a colour.
double luminance(const glm::vec3& c) {
  return 0.2126 * double(c.x) + 0.7152 * double(c.y) + 0.0722 * double(c.z);
}

double mean_luminance(const Texture& t) {
  if (t.width <= 0 || t.height <= 0) return 0.0;
  const int step_x = std::max(1, t.width / 256), step_y = std::max(1, t.height / 256);
  double sum = 0.0;
  std::size_t n = 0;
  for (int j = 0; j < t.height; j += step_y)
    for (int i = 0; i < t.width; i += step_x, ++n) sum += luminance(t.texel(i, j));
  return n > 0 ? sum / double(n) : 0.0;
}

// An object's albedos, the luminance of each material its triangles use: its file's own (a
// texture's mean texel where it has one, kd else), indexed by material_of; or one, the scene's
// material it names or the default.
struct Albedos {
  bool own = false;
  std::vector<double> of;
};
Albedos albedos_of(const Scene& scene, const Object& o) {
  const Mesh& m = o.mesh;
  Albedos a;
  a.own = o.material < 0 && !m.materials.empty() && m.material_of.size() == m.triangles.size();
  if (!a.own) {
    a.of = {o.material >= 0 && std::size_t(o.material) < scene.materials.size()
                ? luminance(scene.materials[std::size_t(o.material)].kd)
                : luminance(Material{}.kd)};
    return a;
  }
  for (std::size_t k = 0; k < m.materials.size(); ++k)
    a.of.push_back(k < m.textures.size() && m.textures[k] ? mean_luminance(*m.textures[k])
                                                          : luminance(m.materials[k].kd));
  return a;
}

}  // namespace

double rig_exposure(const Scene& scene) {
  // The model's mean albedo: each triangle's area weighting its material's. Where every
  // material is of one albedo (a model of the default material, above all), that is the mean,
  // and no area is summed.
  const double reference = luminance(Material{}.kd);
  std::vector<Albedos> objects;
  bool one = true;
  for (const Object& o : scene.objects)
    if (!o.ground) {
      objects.push_back(albedos_of(scene, o));
      for (double v : objects.back().of) one = one && v == objects.front().of.front();
    }
  double mean = objects.empty() ? reference : objects.front().of.front();
  if (!one) {
    double area = 0.0, albedo = 0.0;
    std::size_t i = 0;
    for (const Object& o : scene.objects) {
      if (o.ground) continue;
      const Mesh& m = o.mesh;
      const Albedos& a = objects[i++];
      for (std::size_t t = 0; t < m.triangles.size(); ++t) {
        const glm::uvec3 v = m.triangles[t];
        const double s = 0.5 * glm::length(glm::cross(glm::dvec3(m.positions[v.y] - m.positions[v.x]),
                                                       glm::dvec3(m.positions[v.z] - m.positions[v.x])));
        const std::uint32_t k = a.own ? m.material_of[t] : 0;
        area += s, albedo += s * (k < a.of.size() ? a.of[k] : reference);
      }
    }
    mean = area > 0.0 ? albedo / area : reference;
  }
  if (!(mean > 0.0)) return 1.0;
  return std::clamp(std::sqrt(reference / mean), 1.0, kMaxRigExposure);
}

namespace {

// A model's two lights, in the camera's frame (right, up and back towards the eye), each at the
// eye's distance from the centre: a key from the upper left, well to the side of the eye
// (−1.2 right + up + 0.5 back), so that the side turned from it falls into shade and a scan's
// folds read; a weak fill from the right at the eye's height (right + 0.5 back − 0.1 up). With
// kModelAmbient they give a model's own pixels a 5th percentile of at most 90 and a 95th of at
// least 200 in sRGB codes (docs/performance.md: the look of a model).
void place_light_rig(Scene& scene) {
  const CameraDesc& c = scene.camera;
  const glm::dvec3 back = glm::normalize(c.eye - c.look_at);
  const glm::dvec3 right = glm::normalize(glm::cross(c.up, back));
  const glm::dvec3 up = glm::cross(back, right);
  const double distance = glm::length(c.eye - c.look_at);
  // Metered on the model's albedo (rig_exposure): 1 for the default material.
  scene.light_rig_exposure = rig_exposure(scene);
  const float exposure = float(scene.light_rig_exposure);
  LightDesc key, fill;
  key.position = c.look_at + distance * glm::normalize(-1.2 * right + 1.0 * up + 0.5 * back);
  key.intensity = glm::vec3(kKeyLight * exposure);
  fill.position = c.look_at + distance * glm::normalize(1.0 * right - 0.1 * up + 0.5 * back);
  fill.intensity = glm::vec3(kFillLight * exposure);
  scene.ambient = glm::vec3(kModelAmbient * exposure);
  // The ground (--ground) keeps its look: its albedo over the exposure.
  for (Object& o : scene.objects)
    if (o.ground && !o.mesh.materials.empty())
      o.mesh.materials[0].ka = o.mesh.materials[0].kd = glm::vec3(kGroundAlbedo / exposure);
  // Placed anew at every framing: which of them casts shadows (--shadows: the key) stays.
  for (std::size_t i = 0; i < std::min<std::size_t>(2, scene.lights.size()); ++i)
    (i == 0 ? key : fill).shadows = scene.lights[i].shadows;
  scene.lights = {key, fill};
}

}  // namespace

void fit_camera(Scene& scene) {
  const WorldBounds bounds = framed_bounds(scene);
  if (bounds.is_empty()) return;
  const glm::dvec3 lo = bounds.lo, hi = bounds.hi;
  CameraDesc& c = scene.camera;
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * glm::length(hi - lo), 1e-9 * glm::length(centre) + 1e-30);
  const double tan_y = std::tan(c.fov_y_deg * 3.14159265358979323846 / 360.0);
  const double aspect = double(scene.image.width) / double(scene.image.height);
  const double half = std::atan(std::min(tan_y, aspect * tan_y));
  const glm::dvec3 direction = c.orbit ? orbit_direction(c) : glm::normalize(c.eye - c.look_at);
  c.look_at = centre;
  c.eye = centre + direction * (kFitMargin * radius / std::sin(half));
}

void add_ground(Scene& scene) {
  for (const Object& o : scene.objects)
    if (o.ground) return;
  // Darker than a model's default material (kd 0.8), so that a model stands out from it.
  Material ground;
  ground.ka = ground.kd = glm::vec3(kGroundAlbedo);
  ground.ks = glm::vec3(0.f);
  Object g;
  g.material = -1;  // its own, with its fade (below)
  g.label = fmt::format("objects[{}] (the ground)", scene.objects.size());
  g.where = "--ground";
  g.shape.kind = AnalyticShape::Kind::Plane;
  g.shape.size = 1.0;  // scaled to the objects by place_ground
  g.shape.subdivisions = 32;
  g.mesh = tessellate(g.shape);
  // Its material and the texture coordinates of its fade (made where it is lit: prepare, which
  // fills the texture it leaves empty): the plane's corners at the centres of the corner texels,
  // so that no lookup wraps to the far edge.
  g.mesh.materials = {ground};
  g.mesh.material_names = {"(the ground)"};
  g.mesh.material_of.assign(g.mesh.triangle_count(), 0);
  g.mesh.textures = {nullptr};
  g.mesh.uvs.clear();
  g.mesh.uv_corners.clear();
  for (const glm::vec3& p : g.mesh.positions)
    g.mesh.uvs.emplace_back((0.5f + (p.x + 0.5f) * (kGroundTexture - 1)) / kGroundTexture,
                            (0.5f + (p.z + 0.5f) * (kGroundTexture - 1)) / kGroundTexture);
  g.triangles = double(g.mesh.triangle_count());
  g.ground = true;
  scene.objects.push_back(std::move(g));
}

void frame_scene(Scene& scene) {
  place_ground(scene);
  if (scene.camera.fit) fit_camera(scene);
  if (scene.light_rig) place_light_rig(scene);
}

SceneFile load_any_scene(const std::filesystem::path& path) {
  if (path.empty()) return default_scene();
  if (is_model_file(path)) return SceneFile{model_scene(path), RenderOptions{}};
  const std::string ext = lower_extension(path);
  if (!ext.empty() && ext != ".toml")
    throw InputError(fmt::format("{}: '{}' is not a format shadelab reads: a scene (.toml) or a "
                                 "model (.obj .ply .stl .off .gltf .glb)",
                                 path.string(), ext));
  return load_scene(path);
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
  const AutoNormals normals = auto_normals(o.mesh, true, path);
  o.normals = normals.source, o.normals_why = normals.why, o.crease_deg = normals.crease_deg;
  o.triangles = double(o.mesh.triangle_count());
  scene.warnings = o.mesh.warnings;
  scene.objects.push_back(std::move(o));
  CameraDesc& c = scene.camera;
  c.fit = c.orbit = true;
  scene.light_rig = true;
  scene.ambient = glm::vec3(kModelAmbient);
  // A grey of 0.2 in sRGB terms (as f3d's), as the linear colour the image holds.
  scene.image.background = glm::vec3(float(std::pow((kModelBackgroundSrgb + 0.055) / 1.055, 2.4)));
  frame_scene(scene);
  return scene;
}

}  // namespace shadelab
