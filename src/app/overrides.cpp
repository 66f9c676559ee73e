#include "app/overrides.h"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "shadelab/image.h"

#include "app/rules.h"
#include "base/parallel.h"
#include "scene/objects.h"

namespace shadelab::app {

void check(const SceneOverrides& o) {
  const auto name = [](const char* flag, const std::optional<std::string>& v, auto e) {
    if (v) require_choice(flag, *v, names_of<decltype(e)>());
  };
  name("--core", o.core, Core{});
  name("--shading", o.shading, ShadingMode{});
  name("--specular", o.specular, SpecularModel{});
  name("--interp", o.interp, Interp{});
  name("--bvh-quality", o.bvh_quality, BvhQuality{});
  if (o.spp) require("--spp", spp_rule(*o.spp), *o.spp);
  if (o.threads) require("--threads", range_problem(*o.threads, kThreadsRange), *o.threads);
  if (o.width) require("--width", range_problem(*o.width, kImageSideRange), *o.width);
  if (o.height) require("--height", range_problem(*o.height, kImageSideRange), *o.height);
  if (o.shadow_map)
    require("--shadow-map", range_problem(*o.shadow_map, kShadowMapRange), *o.shadow_map);
  if (o.azimuth) require("--azimuth", number_problem(*o.azimuth, -360, 360), *o.azimuth);
  if (o.elevation) require("--elevation", number_problem(*o.elevation, -89.9, 89.9), *o.elevation);
  if (o.up) require_choice("--up", *o.up, kUpAxes);
  if (o.background) check_background(*o.background);
  if (o.normals) require_choice("--normals", *o.normals, normal_names());
  if (o.crease) require("--crease", number_problem(*o.crease, 0.0, 180.0), *o.crease);
}

const std::vector<std::string>& normal_names() {
  static const std::vector<std::string> names = {"average", "area", "angle", "file", "auto"};
  return names;
}

namespace {

// --normals and --crease on every mesh object (not an analytic shape's, not the ground).
void apply_normals(const SceneOverrides& o, Scene& scene) {
  if (!o.normals && !o.crease) return;
  const char* flags = o.normals && o.crease ? "--normals and --crease" : o.normals ? "--normals" : "--crease";
  bool any = false;
  for (Object& obj : scene.objects) {
    if (obj.shape.kind != AnalyticShape::Kind::None || obj.ground) continue;
    any = true;
    if (o.normals && *o.normals == "auto") {
      const AutoNormals a = auto_normals(obj.mesh, true, obj.where);
      obj.normals = a.source, obj.normals_why = a.why;
      if (!o.crease) obj.crease_deg = a.crease_deg;
    } else if (o.normals) {
      const NormalSource kinds[] = {NormalSource::Average, NormalSource::Area, NormalSource::Angle,
                                    NormalSource::File};
      const auto at = std::find(normal_names().begin(), normal_names().end(), *o.normals);
      obj.normals = kinds[at - normal_names().begin()];
      obj.normals_why = "--normals " + *o.normals;
      if (obj.normals == NormalSource::File && obj.mesh.normals.empty())
        throw InputError(
            fmt::format("{}: --normals file: {} has no normals in its file", scene.name, obj.label));
    }
    if (o.crease) obj.crease_deg = *o.crease;
  }
  if (!any)
    throw InputError(fmt::format("{}: {} set a mesh's normals, and the scene has none (its "
                                 "shapes' normals are exact)",
                                 scene.name, flags));
}

}  // namespace

std::vector<double> parse_background(const std::string& text) {
  std::vector<double> rgb;
  std::size_t at = 0;
  for (;;) {
    const std::size_t comma = text.find(',', at);
    rgb.push_back(parse_number(text.substr(at, comma == std::string::npos ? comma : comma - at)));
    if (comma == std::string::npos) return rgb;
    at = comma + 1;
  }
}

void check_background(const std::vector<double>& rgb, std::string given) {
  if (given.empty())
    for (const double v : rgb) given += fmt::format("{}{}", given.empty() ? "" : ",", v);
  if (rgb.size() != 3)
    throw InputError(fmt::format(
        "--background: three numbers R,G,B from 0 to 1 (sRGB), not '{}'", given));
  for (const double v : rgb)
    if (!(v >= 0.0 && v <= 1.0))
      throw InputError(fmt::format(
          "--background: R, G and B are sRGB, each a number from 0 to 1, not '{}'", given));
}

void apply(const SceneOverrides& o, SceneFile& file) {
  Scene& scene = file.scene;
  check(o);
  if (o.strict && !scene.warnings.empty())
    throw InputError(fmt::format("{}: {} warning{} (--strict: a warning is an error)", scene.name,
                                 scene.warnings.size(), scene.warnings.size() == 1 ? "" : "s"));
  RenderOptions& r = file.render;
  if (o.core) r.core = pick<Core>(*o.core);
  if (o.shading) r.shading = pick<ShadingMode>(*o.shading);
  if (o.specular) r.specular = pick<SpecularModel>(*o.specular);
  if (o.interp) r.interp = pick<Interp>(*o.interp);
  if (o.bvh_quality) r.bvh_quality = pick<BvhQuality>(*o.bvh_quality);
  if (o.spp) r.spp = *o.spp;
  if (o.threads) r.threads = *o.threads;
  if (o.width) scene.image.width = *o.width;
  if (o.height) scene.image.height = *o.height;
  if (o.background) {  // sRGB, as given, to the linear colour the scene holds
    const std::vector<double>& b = *o.background;
    scene.image.background =
        glm::vec3(decode_srgb(float(b[0])), decode_srgb(float(b[1])), decode_srgb(float(b[2])));
  }
  if (o.shadow_map) r.shadow_map = *o.shadow_map;
  apply_normals(o, scene);
  if (o.shadows) {
    if (scene.lights.empty())
      throw InputError(
          fmt::format("{}: --shadows: the scene has no light to cast them (ambient "
                      "light alone casts none)",
                      scene.name));
    for (std::size_t i = 0; i < scene.lights.size(); ++i)
      scene.lights[i].shadows = !scene.light_rig || i == 0;  // a rig's key light
    if (scene.lights.size() > std::size_t(kMaxShadowLights))
      throw InputError(fmt::format("{}: --shadows: {} lights; at most {} cast shadows", scene.name,
                                   scene.lights.size(), kMaxShadowLights));
  }
  CameraDesc& c = scene.camera;
  if (o.ground && !c.fit)
    throw InputError(
        fmt::format("{}: --ground goes under a fitted camera's objects: a model "
                    "file, or a scene with [camera] fit = true",
                    scene.name));
  if (o.ground) add_ground(scene);
  const bool view = o.azimuth || o.elevation || o.up;
  if (view && !c.fit)
    throw InputError(
        fmt::format("{}: --azimuth, --elevation and --up turn a fitted camera: a "
                    "model file, or a scene with [camera] fit = true",
                    scene.name));
  if (o.up) {
    const std::string& u = *o.up;
    const double sign = u[0] == '-' ? -1.0 : 1.0;
    c.up = glm::dvec3(u[1] == 'x' ? sign : 0.0, u[1] == 'y' ? sign : 0.0, u[1] == 'z' ? sign : 0.0);
  }
  if (o.azimuth) c.azimuth_deg = *o.azimuth;
  if (o.elevation) c.elevation_deg = *o.elevation;
  if (view) c.orbit = true;
  // A fitted camera is fitted at the size the image has now, in the direction asked.
  if (view || o.width || o.height || o.ground) frame_scene(scene);
}

SceneFile load(const std::string& path, const WarningSink& warn) {
  SceneFile file = load_any_scene(path);
  if (warn)
    for (const std::string& w : file.scene.warnings) warn(w);
  return file;
}

SceneFile read_and_apply(const SceneOverrides& overrides, const std::function<SceneFile()>& read) {
  if (overrides.threads && *overrides.threads > 0) set_default_threads(*overrides.threads);
  SceneFile file = read();
  apply(overrides, file);
  set_default_threads(resolve_threads(file.render.threads));
  return file;
}

}  // namespace shadelab::app
