// The scene loader: TOML in, a validated SceneFile out (the Scene, and the [render] table as its
// RenderOptions). Every key is optional, every unknown key is an error, and every error names
// file:line:column and the key's path. The sections are read here; the objects by
// scene/objects.cpp, each table by TableReader (scene/toml_reader.h).
#include "shadelab/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <functional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "base/input.h"
#include "kDefaultSceneToml.h"
#include "scene/animation.h"
#include "scene/objects.h"
#include "scene/toml_reader.h"
#include "shadelab/error.h"
#include "shadelab/names.h"

namespace shadelab {

namespace {

// [[camera.keys]]: frame (in the animation's), and eye and/or look_at; in frame order.
void read_camera_keys(TableReader& camera, const std::string& file, Animation& animation) {
  const toml::array* a = camera.array_of_tables("keys");
  if (!a) return;
  for (std::size_t i = 0; i < a->size(); ++i) {
    TableReader r(file, *a->get(i)->as_table(), fmt::format("camera.keys[{}]", i));
    CameraKey k;
    if (!r.has("frame")) r.fail_value("frame", "is needed: the frame the key is at");
    k.frame = int(r.integer("frame", 0, 0, animation.frames - 1));
    if (!animation.camera_keys.empty() && k.frame <= animation.camera_keys.back().frame)
      r.fail_value("frame", fmt::format("must come after the previous key's {}",
                                        animation.camera_keys.back().frame));
    k.has_eye = r.has("eye"), k.has_look_at = r.has("look_at");
    if (!k.has_eye && !k.has_look_at) r.fail_value("frame", "has a key without eye or look_at");
    k.eye = r.vec3("eye", k.eye);
    k.look_at = r.vec3("look_at", k.look_at);
    r.finish();
    animation.camera_keys.push_back(k);
  }
}

void read_camera(TableReader& r, CameraDesc& c, const std::string& file, Animation& animation) {
  c.eye = r.vec3("eye", c.eye);
  c.look_at = r.vec3("look_at", c.look_at);
  c.up = r.vec3("up", c.up);
  c.fov_y_deg = r.number("fov_y", c.fov_y_deg);
  c.near = r.number("near", c.near, 0.0, HUGE_VAL, "≥ 0");
  c.fit = r.boolean("fit", c.fit);
  // A fitted camera's view by angles about `up` (scene.h's CameraDesc::orbit).
  for (const char* key : {"azimuth", "elevation"}) {
    if (!r.has(key)) continue;
    if (!c.fit) r.fail_value(key, "turns a fitted camera: needs fit = true");
    c.orbit = true;
  }
  c.azimuth_deg = r.number("azimuth", c.azimuth_deg, -360.0, 360.0, "from -360 to 360");
  c.elevation_deg = r.number("elevation", c.elevation_deg, -89.9, 89.9, "from -89.9 to 89.9");
  read_camera_keys(r, file, animation);
  if (c.fit && !animation.camera_keys.empty())
    r.fail_value("fit", "cannot frame a camera that follows keys");
  r.finish();
  const CameraProblem problem = camera_problem(c);
  if (!problem.what) return;
  // At the key the problem is about, or at the one the file gives that makes it so.
  for (const char* key : {problem.key, "look_at", "eye", "up", "fov_y"})
    if (r.has(key)) r.fail_at(r.node(key)->source(), fmt::format("camera: {}", problem.what));
  throw InputError(fmt::format("camera: {}", problem.what));
}

void read_animation(TableReader& r, Animation& a) {
  a.frames = int(r.integer("frames", a.frames, 1, 100000));
  a.fps = r.number("fps", a.fps, 1e-3, 1e6, "in [0.001, 10⁶]");
  r.finish();
}

void read_image(TableReader& r, ImageSettings& im) {
  im.width = int(r.integer("width", im.width, 1, kMaxImageSide));
  im.height = int(r.integer("height", im.height, 1, kMaxImageSide));
  im.background = r.colour("background", im.background);
  r.finish();
}

void read_render(TableReader& r, RenderOptions& s) {
  s.core = Core(r.choice("core", int(s.core), names_of<Core>()));
  s.shading = ShadingMode(r.choice("shading", int(s.shading), names_of<ShadingMode>()));
  s.specular = SpecularModel(r.choice("specular", int(s.specular), names_of<SpecularModel>()));
  s.interp = Interp(r.choice("interp", int(s.interp), names_of<Interp>()));
  s.bvh_quality =
      BvhQuality(r.choice("bvh_quality", int(s.bvh_quality), names_of<BvhQuality>()));
  s.two_sided = r.boolean("two_sided", s.two_sided);
  const long long spp = r.integer("spp", s.spp, 1, kMaxSpp);
  if (const char* problem = spp_problem(spp)) r.fail_value("spp", problem);
  s.spp = int(spp);
  s.threads = int(r.integer("threads", s.threads, 0, 1024));
  s.shadow_map = int(r.integer("shadow_map", s.shadow_map, kMinShadowMap, kMaxShadowMap));
  s.shadow_bias = r.number("shadow_bias", s.shadow_bias, 0.0, 1e3, "from 0 to 1000 texels");
  s.shadow_slope_bias =
      r.number("shadow_slope_bias", s.shadow_slope_bias, 0.0, 1e3, "from 0 to 1000 texels");
  s.shadow_filter =
      ShadowFilter(r.choice("shadow_filter", int(s.shadow_filter), names_of<ShadowFilter>()));
  const long long pcf = r.integer("shadow_pcf", s.shadow_pcf, 1, 15);
  if (pcf % 2 == 0) r.fail_value("shadow_pcf", "must be odd (1, 3, 5, … 15): k × k texels round the sample's");
  s.shadow_pcf = int(pcf);
  r.finish();
}

Material read_material(TableReader& r) {
  Material m;
  m.ka = r.colour("ka", m.ka);
  m.kd = r.colour("kd", m.kd);
  m.ks = r.colour("ks", m.ks);
  m.ns = float(r.number("ns", m.ns));
  if (const char* problem = ns_problem(m.ns); problem && r.has("ns")) r.fail_value("ns", problem);
  r.finish();
  return m;
}

LightDesc read_light(TableReader& r) {
  LightDesc l;
  l.directional = r.choice("type", 0, {"point", "directional"}) == 1;
  l.intensity = r.colour("intensity", l.intensity);
  if (l.directional) {
    l.direction = r.vec3("direction", l.direction);
    if (const char* problem = direction_problem(l.direction)) r.fail_value("direction", problem);
  } else {
    l.position = r.vec3("position", l.position);
    const glm::dvec3 c = r.vec3("attenuation", glm::dvec3(l.attenuation));
    if (r.has("attenuation") && (c.x < 0 || c.y < 0 || c.z < 0 || c.x + c.y + c.z <= 0))
      r.fail_value("attenuation", "must be ≥ 0 with at least one coefficient > 0");
    l.attenuation = glm::vec3(c);
  }
  l.shadows = r.boolean("shadows", l.shadows);
  r.finish();
  return l;
}

}  // namespace

void retessellate(Object& o, int t) {
  if (set_resolution(o.shape, t)) o.mesh = tessellate(o.shape);
}

const char* spp_problem(long long spp) {
  const long long k = std::llround(std::sqrt(double(spp)));
  if (spp < 1 || spp > kMaxSpp || k * k != spp)
    return "must be a perfect square from 1 to 256 (1, 4, 9, 16, …)";
  return nullptr;
}

const char* colour_problem(const glm::dvec3& rgb) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(rgb[i])) return "must hold finite numbers";
    if (rgb[i] < 0) return "must be ≥ 0";
    if (rgb[i] > double(std::numeric_limits<float>::max()))
      return "must be at most 3.4e38 (a float's range)";
  }
  return nullptr;
}

const char* ns_problem(double ns) {
  return ns >= 0.0 && ns <= 1e6 ? nullptr : "must be ≥ 0 (and at most 1e6)";
}

const char* finite_problem(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) ? nullptr
                                                                       : "must hold finite numbers";
}

const char* direction_problem(const glm::dvec3& v) {
  if (const char* p = finite_problem(v)) return p;
  return glm::length(v) > 0.0 ? nullptr : "must not be zero";
}

const char* scale_problem(const glm::dvec3& v) {
  if (const char* p = finite_problem(v)) return p;
  return v.x != 0.0 && v.y != 0.0 && v.z != 0.0 ? nullptr : "must not be zero";
}

bool Scene::animated() const { return animation.frames > 1; }

bool Scene::casts_shadows() const {
  return std::any_of(lights.begin(), lights.end(), [](const LightDesc& l) { return l.shadows; });
}

std::size_t Scene::triangle_count() const {
  std::size_t n = 0;
  for (const Object& o : objects) n += o.mesh.triangle_count();
  return n;
}

namespace {

// [camera], which must be one at every frame of its path.
void read_camera_table(TableReader& top, const std::string& name, Scene& scene) {
  const toml::table* t = top.table("camera");
  if (!t) return;
  TableReader r(name, *t, "camera");
  read_camera(r, scene.camera, name, scene.animation);
  for (int f = 0; f < scene.animation.frames && !scene.animation.camera_keys.empty(); ++f)
    if (const CameraProblem p = camera_problem(camera_at(scene, f)); p.what)
      r.fail_value("keys", fmt::format("put the camera where it cannot be at frame {}: {}", f,
                                       p.what));
}

// [materials.NAME] tables, in the file's order.
void read_materials(TableReader& top, const std::string& name, Scene& scene) {
  const toml::table* t = top.table("materials");
  if (!t) return;
  for (auto&& [key, node] : *t) {
    const std::string mname(key.str());
    const std::string path = fmt::format("materials.{}", mname);
    if (!node.is_table())
      throw InputError(fmt::format("{}:{}:{}: {} must be a table", name, node.source().begin.line,
                                   node.source().begin.column, path));
    TableReader r(name, *node.as_table(), path);
    scene.material_names.push_back(mname);
    scene.materials.push_back(read_material(r));
  }
}

// [[lights]], at most kMaxShadowLights of them casting shadows.
void read_lights(TableReader& top, const std::string& name, Scene& scene) {
  const toml::array* a = top.array_of_tables("lights");
  if (!a) return;
  for (std::size_t i = 0; i < a->size(); ++i) {
    TableReader r(name, *a->get(i)->as_table(), fmt::format("lights[{}]", i));
    scene.lights.push_back(read_light(r));
    const auto casting = std::count_if(scene.lights.begin(), scene.lights.end(),
                                       [](const LightDesc& l) { return l.shadows; });
    if (scene.lights.back().shadows && casting > kMaxShadowLights)
      r.fail_key("shadows", fmt::format("at most {} lights cast shadows", kMaxShadowLights));
  }
}

}  // namespace

SceneFile parse_scene(const std::string& text, const std::string& name,
                      const std::filesystem::path& base, const SceneLimits& limits) {
  check_toml_key_depth(text, name);
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: {}", name, e.source().begin.line,
                                 e.source().begin.column, printable(e.description())));
  }
  SceneFile file;
  Scene& scene = file.scene;
  scene.name = name;
  ShapeBudget generated{0.0, limits.max_generated_triangles};
  TableReader top(name, root, "");
  scene.ambient = top.colour("ambient", scene.ambient);
  if (const toml::table* t = top.table("animation")) {
    TableReader r(name, *t, "animation");
    read_animation(r, scene.animation);
  }
  read_camera_table(top, name, scene);
  if (const toml::table* t = top.table("image")) {
    TableReader r(name, *t, "image");
    read_image(r, scene.image);
  }
  if (const toml::table* t = top.table("render")) {
    TableReader r(name, *t, "render");
    read_render(r, file.render);
  }
  read_materials(top, name, scene);
  read_lights(top, name, scene);
  std::vector<std::function<Mesh()>> generators;
  std::vector<MorphSource> morphs;
  if (const toml::array* a = top.array_of_tables("objects")) {
    generators.resize(a->size());
    morphs.resize(a->size());
    for (std::size_t i = 0; i < a->size(); ++i) {
      TableReader r(name, *a->get(i)->as_table(), fmt::format("objects[{}]", i));
      const bool load = !limits.load_geometry || limits.load_geometry(i);
      scene.objects.push_back(
          read_object(r, i, scene, base, generated, load, generators[i], morphs[i]));
    }
  }
  top.finish();
  for (const Object& o : scene.objects)
    scene.warnings.insert(scene.warnings.end(), o.mesh.warnings.begin(), o.mesh.warnings.end());
  for (std::size_t i = 0; i < generators.size(); ++i) {
    if (generators[i]) scene.objects[i].mesh = generators[i]();
    if (morphs[i].generate)
      scene.objects[i].morph_to =
          check_morph(scene.objects[i].mesh, morphs[i].generate(), morphs[i].where);
  }
  // A scene read in part (limits.load_geometry) cannot see all its bounds: its reader frames it.
  if (scene.camera.fit && !limits.load_geometry) fit_camera(scene);
  return file;
}

SceneFile load_scene(const std::filesystem::path& path) {
  return load_scene(path, SceneLimits{});
}

SceneFile load_scene(const std::filesystem::path& path, const SceneLimits& limits) {
  const std::string name = path.string();
  return parse_scene(read_regular_file(path, name, kMaxSceneBytes, "a scene"), name,
                     path.parent_path(), limits);
}

SceneFile default_scene(const SceneLimits& limits) {
  return parse_scene(kDefaultSceneToml, "<default scene>", ".", limits);
}


}  // namespace shadelab
