#include "app/overrides.h"

#include <omp.h>

#include "app/rules.h"
#include "base/parallel.h"

namespace shadelab::app {

void check(const SceneOverrides& o) {
  const auto name = [](const char* flag, const std::optional<std::string>& v, auto e) {
    if (v) require(flag, choice_problem(*v, names_of<decltype(e)>()), *v);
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
  if (o.up) require("--up", choice_problem(*o.up, {"+y", "-y", "+z", "-z", "+x", "-x"}), *o.up);
  if (o.background) {
    if (o.background->size() != 3)
      throw InputError(
          fmt::format("--background: expected R,G,B, not {} numbers", o.background->size()));
    const std::vector<double>& b = *o.background;
    if (const char* why = colour_problem({b[0], b[1], b[2]}))
      throw InputError(fmt::format("--background: {}, not {},{},{}", why, b[0], b[1], b[2]));
  }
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
  if (o.background)
    scene.image.background = glm::vec3((*o.background)[0], (*o.background)[1], (*o.background)[2]);
  if (o.shadow_map) r.shadow_map = *o.shadow_map;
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
