#include "commands.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "app/compare.h"
#include "app/info.h"
#include "app/ranks.h"
#include "app/still.h"
#include "base/memory.h"
#include "base/stats.h"
#include "base/stopwatch.h"
#include "base/words.h"
#include "image/output.h"
#include "scene/animation.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/names.h"
#include "shadelab/scene.h"

namespace shadelab::cli {

namespace {

// Each warning as main() words an error, on rank 0 alone.
void print_warning(const std::string& w) {
  if (app::ranks().root()) fmt::print(stderr, "shadelab: warning: {}\n", printable(w));
}


// A path as the file it names: its folder resolved (".", "..", symlinks), then its name.
std::filesystem::path resolved(const std::string& path) {
  const std::filesystem::path p(path);
  std::error_code ec;
  const std::filesystem::path dir = std::filesystem::absolute(
      p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path(), ec);
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(dir, ec);
  return (ec ? dir : canonical) / p.filename();
}

// Whether two output paths name one file: spelled alike once resolved, or one file already
// (a hard link).
bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return a == b || resolved(a) == resolved(b) || std::filesystem::equivalent(a, b, ec);
}

// Every output is checked before any work: a bad path is exit 2 at once, not after the frame.
void check_outputs(const std::string& image, bool image_required, const std::string& stats) {
  if (image_required || !image.empty()) check_output_path(image, "-o");
  if (stats.empty()) return;
  check_output_file(stats, "--stats");
  if (!image.empty() && same_file(image, stats))
    throw InputError(fmt::format("-o {} and --stats {} name the same file", image, stats));
}

void print_timings(const RenderStats& st) {
  const Timings& t = st.seconds;
  fmt::print(
      "  load {:.3f} s · prepare {:.3f} s · build {:.3f} s · setup {:.3f} s · render {:.3f} s · "
      "write {:.3f} s · total {:.3f} s ({:.1f} Msamples/s)\n",
      t.load, t.prepare, t.build, t.setup, t.render, t.write, t.total,
      st.samples_per_second() * 1e-6);
  if (st.frames > 1)
    fmt::print("  frames  {}: median {:.4f} s · min {:.4f} s (of frames 2–{}) · first {:.4f} s\n",
               st.frames, t.render, t.render_min, st.frames, t.render_first);
}


// The frames --frames asks for (all of an animated scene's by default), checked against -o
// (several frames need a frame number field) and --stats (not one of the frames' files).
FrameRange sequence_range(const RenderArgs& args, const Scene& scene) {
  const FrameRange range = parse_frame_range(
      args.frames.empty() ? fmt::format("0:{}", scene.animation.frames - 1) : args.frames,
      scene.animation.frames);
  if (range.count() > 1 && !has_frame_field(args.output, "-o"))
    throw InputError(fmt::format("-o {}: {} frames need a frame number in the name, e.g. "
                                 "frame_%04d.png",
                                 args.output, range.count()));
  // The stats are not one of the frames (nor the pattern itself).
  if (!args.stats.empty()) {
    if (same_file(args.stats, args.output))
      throw InputError(fmt::format("--stats {} is the frames' pattern -o {}", args.stats,
                                   args.output));
    for (int f = range.first; f <= range.last; ++f)
      if (same_file(args.stats, frame_file(args.output, f)))
        throw InputError(fmt::format("--stats {} names frame {}'s file (-o {})", args.stats, f,
                                     args.output));
  }
  return range;
}

void print_sequence(const RenderArgs& args, const SceneFile& file, const app::Sequence& seq,
                    double load_seconds, const Stopwatch& total) {
  const Scene& scene = file.scene;
  const FrameRange& range = seq.range;
  const std::vector<app::FrameTimes>& times = seq.times;
  const std::size_t triangles = seq.triangles;
  double build = 0, render = 0;
  bool refitted = false;
  for (const app::FrameTimes& t : times)
    build += t.build, render += t.render, refitted = refitted || t.refitted;
  const std::string files =
      range.count() == 1 ? fmt::format("1 frame, {}", frame_file(args.output, range.first))
                         : fmt::format("{} frames, {} … {}", range.count(),
                                       frame_file(args.output, range.first),
                                       frame_file(args.output, range.last));
  fmt::print("wrote {} ({}×{}, {} core, {} shading; {} triangles)\n", files, scene.image.width,
             scene.image.height, seq.core, seq.shading, triangles);
  fmt::print(
      "  load {:.3f} s · BVH {:.3f} s a frame ({}) · render {:.4f} s a frame · "
      "total {:.3f} s\n",
      load_seconds, build / double(times.size()),
      refitted                   ? "refit"
      : seq.bvh_update == "none" ? "none"
                                 : "rebuilt",
      render / double(times.size()), total.seconds());
}


// The image and its stats, committed together: neither replaces an old file unless both were
// written whole. Sets the write and total seconds of the still's stats, as the image is written.
void write_still(const RenderArgs& args, app::Still& still, const Stopwatch& total) {
  const Stopwatch sw;
  OutputFile image_file(args.output);
  write_image(still.frame.image, image_file, WriteOptions{args.png_compression});
  image_file.finish();
  still.stats.seconds.write = sw.seconds();
  still.stats.seconds.total = total.seconds();
  if (args.stats.empty()) {
    image_file.commit();
    return;
  }
  OutputFile stats_file(args.stats);
  stats_file.write(app::still_json(still));
  commit_together({&image_file, &stats_file});
}

void print_still(const RenderArgs& args, const app::Still& still) {
  const RenderStats& st = still.stats;
  const FrameMemory& memory = still.memory;
  const app::RankReport& ranks_seen = still.ranks;
  fmt::print("wrote {} ({}×{}, {} spp; {} core, {} shading; {} triangles; {} threads)\n",
             args.output, st.width, st.height, st.spp, st.core, st.shading, st.triangles,
             st.threads);
  print_timings(st);
  fmt::print("  memory  estimated {}\n", memory.describe());
  const std::size_t size = std::size_t(app::ranks().size);
  for (std::size_t r = 0; r < size && size > 1; ++r)
    fmt::print("  rank {}  {}: {} triangles, peak {}\n", r, ranks_seen.hosts[r],
               std::size_t(ranks_seen.triangles[r]), human_bytes(ranks_seen.peak_bytes[r]));
}

// The scene a render reads (this rank's share with --distribute objects), its overrides applied,
// with the outputs checked first where they can be: a still's -o and --stats before the scene is
// read, and a frame number field in the name of a still refused.
SceneFile load_for_render(const RenderArgs& args) {
  const bool pattern = has_frame_field(args.output, "-o");
  const auto refuse_still_pattern = [&] {
    throw InputError(fmt::format("-o {}: a frame number in the name of a still; name the one "
                                 "file, or render frames with --frames",
                                 args.output));
  };
  // A model file is a still: its pattern is refused before it is loaded.
  if (pattern && args.frames.empty() && is_model_file(args.scene)) refuse_still_pattern();
  if (!pattern) check_outputs(args.output, true, args.stats);
  const app::WarningSink warn = args.quiet ? app::WarningSink() : print_warning;
  SceneFile file = app::read_and_apply(args.overrides, [&] {
    return args.distribute == "objects"
               ? app::load_share(args.scene, !args.frames.empty(), args.overrides.shadows, warn)
               : app::load(args.scene, warn);
  });
  if (pattern && !file.scene.animated() && args.frames.empty()) refuse_still_pattern();
  app::check_core(file.scene, file.render.core);
  return file;
}

// The frames of an animated scene (or --frames of any scene), each written to its own file as
// soon as it is rendered (atomically, as every image), with a progress bar over the frames.
int run_sequence(const RenderArgs& args, const SceneFile& file, double load_seconds,
                 const Stopwatch& total) {
  const FrameRange range = sequence_range(args, file.scene);
  const bool refit = args.bvh_update == "refit";
  const app::Sequence seq =
      app::render_sequence(file, range, refit, !args.quiet, [&](int f, const Image& image) {
        write_image(image, frame_file(args.output, f), WriteOptions{args.png_compression});
      });
  if (!app::ranks().root()) return kExitOk;
  if (!args.stats.empty())
    write_file_atomically(args.stats, app::sequence_json(file, seq, load_seconds, total.seconds()));
  if (!args.quiet) print_sequence(args, file, seq, load_seconds, total);
  return kExitOk;
}

}  // namespace

int run_render(const RenderArgs& args) {
  const Stopwatch total;
  Stopwatch sw;
  SceneFile file = load_for_render(args);
  const double load_seconds = sw.seconds();
  if (file.scene.animated() || !args.frames.empty()) {
    check_output_path(frame_file(args.output, 0), "-o");
    if (!args.stats.empty()) check_output_file(args.stats, "--stats");
    return run_sequence(args, file, load_seconds, total);
  }
  app::StillOptions options;
  options.repeat = args.repeat;
  options.progress = !args.quiet;
  options.by_objects = args.distribute == "objects";
  app::Still still = app::render_still(file, options);
  if (!app::ranks().root()) return kExitOk;
  still.stats.seconds.load = load_seconds;
  write_still(args, still, total);
  if (!args.quiet) print_still(args, still);
  return kExitOk;
}

namespace {

// compare's console report of figures `c` (and the shadows') between frames a and b.
void print_compare(const CompareArgs& args, const app::CompareResult& r) {
  const app::CompareOptions& o = args.options;
  const Comparison& c = r.figures;
  const double a = r.a.seconds.render, b = r.b.seconds.render;
  fmt::print("compare {}: {} vs {}, {} shading, {}×{}, {} spp, {} triangles\n", r.scene, o.a,
             o.b, r.shading, r.width, r.height, r.spp, r.triangles);
  fmt::print("  frame   {} {:.4f} s · {} {:.4f} s · {}/{} = {:.2f}\n", o.a, a, o.b, b, o.b, o.a,
             b / a);
  fmt::print("  error   RMSE {:.3g} · PSNR {} · max {:.3g} at ({}, {})\n", c.rmse,
             std::isfinite(c.psnr) ? fmt::format("{:.1f} dB", c.psnr) : std::string("∞"),
             c.max_error, c.max_x, c.max_y);
  fmt::print("  over    {} pixels above {:.4g} ({:.4f} %, {:.4f} % allowed)\n", c.over_threshold,
             o.fail, 100.0 * c.over_fraction, o.fail_percent);
  if (c.non_finite > 0)
    fmt::print("  not finite {} pixels (NaN or infinite in either image): FAIL whatever the "
               "threshold\n",
               c.non_finite);
  if (r.has_visibility)
    fmt::print("  agree   {:.4f} % of samples see the same triangle\n",
               100.0 * c.visibility_agreement);
  else
    fmt::print("  agree   — (the reference core sees surfaces, not triangles)\n");
  const int shadow_lights = r.shadow_lights;
  if (shadow_lights > 0)
    fmt::print("  shadows {:.4f} % of the samples both hit see the shadowing light{} "
               "differently ({} of {})\n",
               100.0 * r.shadows.fraction(), shadow_lights == 1 ? "" : "s", r.shadows.differ,
               r.shadows.samples);
  if (!args.output.empty())
    fmt::print("  wrote   {} (heat map, {}white = {:.3g})\n", args.output,
               r.scale.log ? fmt::format("log scale from {:.3g}, ", r.scale.low()) : "",
               r.scale.full);
  fmt::print("  {}\n", r.pass ? "PASS" : "FAIL");
}

}  // namespace

int run_compare(const CompareArgs& args) {
  app::check(args.options);
  check_outputs(args.output, false, args.stats);
  const Stopwatch sw;
  const app::WarningSink warn = args.quiet ? app::WarningSink() : print_warning;
  const SceneFile file = app::read_and_apply(args.overrides, [&] {
    SceneFile f = app::load(args.scene, warn);
    f.scene = still_of(f.scene, args.frame);
    return f;
  });
  app::CompareOptions options = args.options;
  options.progress = !args.quiet;
  options.heat_map = !args.output.empty();
  const app::CompareResult r = app::compare(file, options, sw.seconds());
  // The heat map and the stats are committed together, as render's image and stats are.
  std::vector<std::unique_ptr<OutputFile>> files;
  if (!args.output.empty()) {
    files.push_back(std::make_unique<OutputFile>(args.output));
    write_image(stack_heat_map(r.heat_map, r.heat_bar), *files.back());
  }
  if (!args.stats.empty()) {
    files.push_back(std::make_unique<OutputFile>(args.stats));
    files.back()->write(app::compare_json(r, options.fail));
  }
  std::vector<OutputFile*> to_commit;
  for (auto& f : files) to_commit.push_back(f.get());
  commit_together(to_commit);
  if (!args.quiet) print_compare(args, r);
  return r.pass ? kExitOk : kExitCompareFailed;
}

namespace {

// An animated scene's frames, its morphing objects and its camera's keys, as info says them.
void print_animation(const Scene& scene) {
  const Animation& a = scene.animation;
  if (!scene.animated()) {
    fmt::print("animation  none (a still)\n");
    return;
  }
  fmt::print("animation  {} frames (0 to {}) at {} fps, {:.3g} s\n", a.frames, a.frames - 1, a.fps,
             a.frames / a.fps);
  for (const Object& o : scene.objects)
    if (!o.morph_to.empty())
      fmt::print("  morph    {}: to {} vertices, {}\n", o.label, o.morph_to.size(), name_of(o.ease));
  for (const CameraKey& k : a.camera_keys) {
    std::string what;
    if (k.has_eye) what += fmt::format("eye ({:.6g}, {:.6g}, {:.6g})", k.eye.x, k.eye.y, k.eye.z);
    if (k.has_look_at)
      what += fmt::format("{}look_at ({:.6g}, {:.6g}, {:.6g})", what.empty() ? "" : ", ",
                          k.look_at.x, k.look_at.y, k.look_at.z);
    fmt::print("  camera   key at frame {}: {}\n", k.frame, what);
  }
}

}  // namespace

int run_info(const InfoArgs& args) {
  SceneFile file = app::load(args.scene, nullptr);  // info lists the warnings itself
  app::apply(args.overrides, file);
  const Scene& scene = file.scene;
  const RenderOptions& render = file.render;
  const app::SceneInfo info = app::describe(file);
  fmt::print("scene      {}\n", scene.name);
  const glm::vec3 bg = scene.image.background, amb = scene.ambient;
  fmt::print("image      {}×{}, {} spp; {} core, {} shading, {} specular, {}; background ({:.6g}, "
             "{:.6g}, {:.6g}) linear\n",
             scene.image.width, scene.image.height, render.spp, name_of(render.core),
             name_of(render.shading), name_of(render.specular),
             render.two_sided ? "two-sided" : "one-sided", bg.x, bg.y, bg.z);
  const CameraDesc& c = scene.camera;
  fmt::print("camera     eye ({:.6g}, {:.6g}, {:.6g}) → look_at ({:.6g}, {:.6g}, {:.6g}), fov_y {}°{}\n",
             c.eye.x, c.eye.y, c.eye.z, c.look_at.x, c.look_at.y, c.look_at.z, c.fov_y_deg,
             c.fit ? " (fitted to the bounds)" : "");
  print_animation(scene);
  const double exposure = scene.light_rig ? scene.light_rig_exposure : 1.0;
  fmt::print("lights     {}; ambient ({}, {}, {}){}\n", scene.lights.size(), amb.x, amb.y, amb.z,
             exposure != 1.0 ? fmt::format("; the rig metered ×{:.3g} for the model's albedo",
                                           exposure)
                             : std::string());
  for (std::size_t i = 0; i < scene.lights.size(); ++i) {
    const LightDesc& l = scene.lights[i];
    const char* casts = l.shadows ? ", casts shadows" : "";
    if (l.directional)
      fmt::print("  [{}] directional, travelling ({}, {}, {}), intensity ({}, {}, {}){}\n", i,
                 l.direction.x, l.direction.y, l.direction.z, l.intensity.x, l.intensity.y,
                 l.intensity.z, casts);
    else
      fmt::print("  [{}] point at ({:.6g}, {:.6g}, {:.6g}), intensity ({}, {}, {}){}\n", i,
                 l.position.x, l.position.y, l.position.z, l.intensity.x, l.intensity.y,
                 l.intensity.z, casts);
  }
  if (scene.casts_shadows())
    fmt::print("shadows    the scanline core's maps {}² texels a face, bias {} + {} tan θ texels, "
               "filter {}{}\n",
               render.shadow_map, render.shadow_bias, render.shadow_slope_bias,
               name_of(render.shadow_filter),
               render.shadow_filter == ShadowFilter::Pcf
                   ? fmt::format(" {}×{}", render.shadow_pcf, render.shadow_pcf)
                   : std::string());
  fmt::print("objects    {}\n", scene.objects.size());
  for (const app::ObjectInfo& o : info.objects) {
    const glm::dvec3 olo = o.bounds.lo, ohi = o.bounds.hi;
    fmt::print(
        "  {}: {} triangles, {} vertices, bounds ({:.4g}, {:.4g}, {:.4g}) – ({:.4g}, {:.4g}, "
        "{:.4g}); normals {}{}\n",
        o.label, o.triangles, o.vertices, olo.x, olo.y, olo.z, ohi.x, ohi.y, ohi.z, o.normals,
        o.materials);
    if (o.degenerate)
      fmt::print("    warning: {} degenerate (zero-area) triangles skipped\n", o.degenerate);
  }
  fmt::print("triangles  {}\n", scene.triangle_count());
  fmt::print("memory     estimated {} for a frame with the {} core; {} available\n",
             info.memory.describe(), name_of(render.core),
             human_bytes(double(info.available)));
  const WorldBounds& all = info.bounds;
  if (!scene.objects.empty())
    fmt::print("bounds     ({:.4g}, {:.4g}, {:.4g}) – ({:.4g}, {:.4g}, {:.4g})\n", all.lo.x,
               all.lo.y, all.lo.z, all.hi.x, all.hi.y, all.hi.z);
  fmt::print("warnings   {}\n", info.warnings.empty() ? std::string("none")
                                                       : fmt::format("{}", info.warnings.size()));
  for (const std::string& w : info.warnings) fmt::print("  {}\n", printable(w));
  return kExitOk;
}

void print_warnings(const Scene& scene) {
  for (const std::string& w : scene.warnings) print_warning(w);
}

}  // namespace shadelab::cli
