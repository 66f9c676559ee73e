#include "commands.h"

#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "shadelab/error.h"
#include "shadelab/film.h"
#include "shadelab/image.h"
#include "shadelab/prepare.h"
#include "shadelab/raycast.h"
#include "shadelab/scene.h"
#include "shadelab/stats.h"
#include "shadelab/transform.h"

namespace shadelab::cli {

namespace {

template <class E>
E pick(const std::string& word, std::initializer_list<const char*> words) {
  int i = 0;
  for (const char* w : words) {
    if (word == w) return E(i);
    ++i;
  }
  throw InputError(fmt::format("unknown value '{}'", word));  // CLI11 has checked already
}

Scene load(const std::string& path) { return path.empty() ? default_scene() : load_scene(path); }

void apply(const SceneOverrides& o, Scene& scene) {
  RenderSettings& r = scene.render;
  if (o.core) r.core = pick<Core>(*o.core, {"raycast", "scanline"});
  if (o.shading) r.shading = pick<ShadingMode>(*o.shading, {"flat", "gouraud", "phong"});
  if (o.specular) r.specular = pick<SpecularModel>(*o.specular, {"phong", "blinn"});
  if (o.interp) r.interp = pick<Interp>(*o.interp, {"perspective", "screen"});
  if (o.spp) r.spp = *o.spp;
  if (o.threads) r.threads = *o.threads;
  if (o.width) scene.image.width = *o.width;
  if (o.height) scene.image.height = *o.height;
}

void check_stats_path(const std::string& path) {
  if (path.empty()) return;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
    throw InputError(fmt::format("--stats {}: directory '{}' does not exist", path, dir.string()));
}

}  // namespace

int run_render(const RenderArgs& args) {
  const Stopwatch total;
  RenderStats st;
  Stopwatch sw;
  Scene scene = load(args.scene);
  apply(args.overrides, scene);
  check_output_path(args.output);
  check_stats_path(args.stats);
  if (scene.render.core == Core::Scanline)
    throw InputError("--core scanline: the scanline core is not available in this build yet");
  st.seconds.load = sw.seconds();

  sw = Stopwatch();
  const PreparedScene ps = prepare(scene);
  st.seconds.prepare = sw.seconds();

  sw = Stopwatch();
  const RaycastCore core(ps);
  st.seconds.build = sw.seconds();

  const int threads = resolve_threads(scene.render.threads);
  Progress progress("rendering", std::size_t((ps.camera.width + RaycastCore::kTileSize - 1) / RaycastCore::kTileSize) *
                                     ((ps.camera.height + RaycastCore::kTileSize - 1) / RaycastCore::kTileSize),
                    !args.quiet);
  sw = Stopwatch();
  const Image image = core.render(threads, progress);
  st.seconds.render = sw.seconds();

  sw = Stopwatch();
  write_image(image, args.output);
  st.seconds.write = sw.seconds();
  st.seconds.total = total.seconds();

  st.scene = scene.name;
  st.core = to_string(scene.render.core);
  st.shading = to_string(scene.render.shading);
  st.specular = to_string(scene.render.specular);
  st.width = ps.camera.width;
  st.height = ps.camera.height;
  st.spp = ps.spp;
  st.threads = threads;
  st.triangles = ps.triangle_count();
  st.objects = ps.objects;
  st.lights = ps.lighting.lights.size();
  if (!args.stats.empty()) write_file_atomically(args.stats, to_json(st) + "\n");
  if (!args.quiet) {
    fmt::print("wrote {} ({}×{}, {} spp; {} core, {} shading; {} triangles; {} threads)\n", args.output,
               st.width, st.height, st.spp, st.core, st.shading, st.triangles, st.threads);
    const Timings& t = st.seconds;
    fmt::print("  load {:.3f} s · prepare {:.3f} s · build {:.3f} s · render {:.3f} s · write {:.3f} s · "
               "total {:.3f} s ({:.1f} Msamples/s)\n",
               t.load, t.prepare, t.build, t.render, t.write, t.total, st.samples_per_second() * 1e-6);
  }
  return kExitOk;
}

int run_info(const std::string& path) {
  const Scene scene = load(path);
  fmt::print("scene      {}\n", scene.name);
  fmt::print("image      {}×{}, {} spp; {} core, {} shading, {} specular, {}\n", scene.image.width,
             scene.image.height, scene.render.spp, to_string(scene.render.core),
             to_string(scene.render.shading), to_string(scene.render.specular),
             scene.render.two_sided ? "two-sided" : "one-sided");
  const CameraDesc& c = scene.camera;
  fmt::print("camera     eye ({}, {}, {}) → look_at ({}, {}, {}), fov_y {}°\n", c.eye.x, c.eye.y, c.eye.z,
             c.look_at.x, c.look_at.y, c.look_at.z, c.fov_y_deg);
  fmt::print("lights     {}\n", scene.lights.size());
  for (std::size_t i = 0; i < scene.lights.size(); ++i) {
    const LightDesc& l = scene.lights[i];
    if (l.directional)
      fmt::print("  [{}] directional, travelling ({}, {}, {}), intensity ({}, {}, {})\n", i, l.direction.x,
                 l.direction.y, l.direction.z, l.intensity.x, l.intensity.y, l.intensity.z);
    else
      fmt::print("  [{}] point at ({}, {}, {}), intensity ({}, {}, {})\n", i, l.position.x, l.position.y,
                 l.position.z, l.intensity.x, l.intensity.y, l.intensity.z);
  }
  fmt::print("objects    {}\n", scene.objects.size());
  glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  std::size_t degenerate = 0;
  for (const Object& o : scene.objects) {
    const glm::dmat4 m = object_to_world(o.transform);
    glm::dvec3 olo(HUGE_VAL), ohi(-HUGE_VAL);
    for (const glm::vec3& p : o.mesh.positions) {
      const glm::dvec3 w(m * glm::dvec4(glm::dvec3(p), 1.0));
      olo = glm::min(olo, w), ohi = glm::max(ohi, w);
    }
    lo = glm::min(lo, olo), hi = glm::max(hi, ohi);
    degenerate += o.mesh.degenerate;
    fmt::print("  {}: {} triangles, {} vertices, bounds ({:.4g}, {:.4g}, {:.4g}) – ({:.4g}, {:.4g}, {:.4g})\n",
               o.label, o.mesh.triangle_count(), o.mesh.positions.size(), olo.x, olo.y, olo.z, ohi.x,
               ohi.y, ohi.z);
    if (o.mesh.degenerate)
      fmt::print("    warning: {} degenerate (zero-area) triangles skipped\n", o.mesh.degenerate);
  }
  fmt::print("triangles  {}\n", scene.triangle_count());
  if (!scene.objects.empty())
    fmt::print("bounds     ({:.4g}, {:.4g}, {:.4g}) – ({:.4g}, {:.4g}, {:.4g})\n", lo.x, lo.y, lo.z, hi.x,
               hi.y, hi.z);
  fmt::print("warnings   {}\n", degenerate ? fmt::format("{} degenerate triangles skipped", degenerate)
                                           : std::string("none"));
  return kExitOk;
}

}  // namespace shadelab::cli
