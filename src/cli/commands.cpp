#include "commands.h"
#include "ranks.h"
#include "rules.h"

#include <omp.h>
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "base/memory.h"
#include "base/progress.h"
#include "base/share.h"
#include "base/stats.h"
#include "base/stopwatch.h"
#include "cores/raycast.h"
#include "cores/reference.h"
#include "frame/film.h"
#include "frame/frame_renderer.h"
#include "image/output.h"
#include "scene/animation.h"
#include "shadelab/compare.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "shadelab/transform.h"

namespace shadelab::cli {

namespace {

template <class E>
E pick(const std::string& word) {
  if (const std::optional<E> e = from_name<E>(word)) return *e;
  throw InputError(fmt::format("unknown value '{}'", word));  // CLI11 has checked already
}

// The scene a command names: the built-in default, a model file as the scene, or a scene file;
// its warnings printed, unless `quiet_warnings` (--quiet; info lists them itself).
Scene load(const std::string& path, bool quiet_warnings = false) {
  Scene scene = load_any_scene(path);
  if (!quiet_warnings) print_warnings(scene);
  return scene;
}

}  // namespace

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
  if (o.up)
    require("--up", choice_problem(*o.up, {"+y", "-y", "+z", "-z", "+x", "-x"}), *o.up);
  if (o.background) {
    if (o.background->size() != 3)
      throw InputError(fmt::format("--background: expected R,G,B, not {} numbers",
                                   o.background->size()));
    const std::vector<double>& b = *o.background;
    if (const char* why = colour_problem({b[0], b[1], b[2]}))
      throw InputError(fmt::format("--background: {}, not {},{},{}", why, b[0], b[1], b[2]));
  }
}

void apply(const SceneOverrides& o, Scene& scene) {
  check(o);
  if (o.strict && !scene.warnings.empty())
    throw InputError(fmt::format("{}: {} warning{} (--strict: a warning is an error)", scene.name,
                                 scene.warnings.size(), scene.warnings.size() == 1 ? "" : "s"));
  RenderSettings& r = scene.render;
  if (o.core) r.core = pick<Core>(*o.core);
  if (o.shading) r.shading = pick<ShadingMode>(*o.shading);
  if (o.specular) r.specular = pick<SpecularModel>(*o.specular);
  if (o.interp) r.interp = pick<Interp>(*o.interp);
  if (o.bvh_quality) r.bvh_quality = pick<BvhQuality>(*o.bvh_quality);
  if (o.spp) r.spp = *o.spp;
  if (o.threads) r.threads = *o.threads;
  if (o.width) scene.image.width = *o.width;
  if (o.height) scene.image.height = *o.height;
  if (o.background) scene.image.background = glm::vec3((*o.background)[0], (*o.background)[1],
                                                       (*o.background)[2]);
  if (o.shadow_map) r.shadow_map = *o.shadow_map;
  if (o.shadows) {
    if (scene.lights.empty())
      throw InputError(fmt::format("{}: --shadows: the scene has no light to cast them (ambient "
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
    throw InputError(fmt::format("{}: --ground goes under a fitted camera's objects: a model "
                                 "file, or a scene with [camera] fit = true",
                                 scene.name));
  if (o.ground) add_ground(scene);
  const bool view = o.azimuth || o.elevation || o.up;
  if (view && !c.fit)
    throw InputError(fmt::format("{}: --azimuth, --elevation and --up turn a fitted camera: a "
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

namespace {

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

// The stats of one core's frame of `scene`.
RenderStats frame_stats(const Scene& scene, const PreparedScene& ps, Core core, const Frame& f) {
  RenderStats st;
  st.scene = scene.name;
  st.core = name_of(core);
  st.shading = name_of(scene.render.shading);
  st.specular = name_of(scene.render.specular);
  st.width = ps.camera.width;
  st.height = ps.camera.height;
  st.spp = ps.spp;
  st.threads = f.threads;
  st.triangles = ps.triangle_count();
  st.objects = ps.objects;
  st.lights = ps.lighting.lights.size();
  st.seconds.build = f.build_seconds;
  st.seconds.setup = f.setup_seconds;
  st.seconds.render = f.render_seconds;
  st.seconds.render_min = f.render_min_seconds;
  st.seconds.render_first = f.render_first_seconds;
  st.frames = f.frames;
  return st;
}

// The frame options a scene's [render] settings give `core`.
FrameOptions frame_options(const Scene& scene, Core core) {
  return FrameOptions()
      .with_core(core)
      .with_interp(scene.render.interp)
      .with_threads(scene.render.threads)
      .with_scene(&scene)
      .with_bvh(scene.render.bvh_quality);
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

}  // namespace

namespace {

// One frame of a sequence: which rank rendered it, and where its time went.
struct FrameTimes {
  int frame = 0, rank = 0;
  double prepare = 0, build = 0, render = 0, write = 0;
  bool refitted = false;
};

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

// This rank's frames of `range`, each written as soon as it is rendered. Under mpirun each rank
// takes the next frame from a counter on rank 0 until none is left; rank 0's bar counts the
// frames it rendered. `triangles`: the last frame's.
std::vector<FrameTimes> render_sequence(const RenderArgs& args, const Scene& scene,
                                        const FrameRange& range, std::size_t& triangles) {
  const Core core = scene.render.core;
  const Ranks& mpi = ranks();
  std::vector<FrameTimes> times;
  SharedCounter next_frame;
  Progress bar(fmt::format("{} frames", range.count()),
               std::size_t(mpi.size > 1 ? (range.count() + mpi.size - 1) / mpi.size : range.count()),
               !args.quiet && mpi.root());
  PreparedScene ps;  // at one address for the whole sequence: the BVH reads its positions
  std::unique_ptr<FrameRenderer> renderer;
  FrameOptions options = frame_options(scene, core).with_movable(args.bvh_update == "refit");
  for (int f; (f = range.first + int(next_frame.next())) <= range.last;) {
    FrameTimes t;
    t.frame = f, t.rank = mpi.rank;
    Stopwatch sw;
    Scene frame = scene_at_frame(scene, f);
    PreparedScene next = prepare_for(core, frame);
    t.prepare = sw.seconds();
    sw = Stopwatch();
    if (renderer && renderer->movable() && next.triangles == ps.triangles) {
      // The same triangles: the new positions go into the array the BVH reads, then refit.
      // (The BVH reads ps's positions and triangles in place: both keep their buffers.)
      std::copy(next.positions.begin(), next.positions.end(), ps.positions.begin());
      next.positions = std::move(ps.positions);
      next.triangles = std::move(ps.triangles);
      ps = std::move(next);
      renderer->update_positions();
      t.refitted = true;
    } else {
      renderer.reset();
      ps = std::move(next);
      options.scene = &frame;
      renderer = std::make_unique<FrameRenderer>(ps, options, false);
    }
    t.build = sw.seconds();
    t.render = renderer->render();
    sw = Stopwatch();
    write_image(renderer->image(), frame_file(args.output, f),
                WriteOptions{args.png_compression});
    t.write = sw.seconds();
    times.push_back(t);
    bar.tick();
  }
  bar.done();
  triangles = ps.triangle_count();
  return times;
}

// Every rank's frames, on rank 0 (the others get none).
std::vector<FrameTimes> gather_frame_times(const std::vector<FrameTimes>& mine) {
  constexpr std::size_t kFields = 7;
  std::vector<double> rows;
  for (const FrameTimes& t : mine)
    rows.insert(rows.end(), {double(t.frame), double(t.rank), t.prepare, t.build,
                             t.refitted ? 1.0 : 0.0, t.render, t.write});
  rows = gather_to_root(rows);
  std::vector<FrameTimes> all;
  for (std::size_t i = 0; i + kFields <= rows.size(); i += kFields) {
    FrameTimes t;
    t.frame = int(rows[i]), t.rank = int(rows[i + 1]), t.prepare = rows[i + 2];
    t.build = rows[i + 3], t.refitted = rows[i + 4] != 0.0, t.render = rows[i + 5];
    t.write = rows[i + 6];
    all.push_back(t);
  }
  return all;
}

void write_sequence_stats(const RenderArgs& args, const Scene& scene, const FrameRange& range,
                          std::size_t triangles, const std::vector<FrameTimes>& times,
                          double load_seconds, const Stopwatch& total) {
  const Core core = scene.render.core;
  nlohmann::ordered_json j;
  j["scene"] = scene.name;
  j["core"] = name_of(core);
  j["shading"] = name_of(scene.render.shading);
  j["width"] = scene.image.width;
  j["height"] = scene.image.height;
  j["spp"] = scene.render.spp;
  j["triangles"] = triangles;
  j["frames"] = scene.animation.frames;
  j["first"] = range.first;
  j["last"] = range.last;
  j["bvh_update"] = core == Core::Raycast ? args.bvh_update : "none";
  j["seconds"] = {{"load", load_seconds}, {"total", total.seconds()}};
  nlohmann::ordered_json per_frame = nlohmann::ordered_json::array();
  for (const FrameTimes& t : times)
    per_frame.push_back({{"frame", t.frame},
                         {"rank", t.rank},
                         {"prepare", t.prepare},
                         {"build", t.build},
                         {"refit", t.refitted},
                         {"render", t.render},
                         {"write", t.write}});
  j["ranks"] = ranks().size;
  j["per_frame"] = per_frame;
  write_file_atomically(args.stats, j.dump(2) + "\n");
}

void print_sequence(const RenderArgs& args, const Scene& scene, const FrameRange& range,
                    std::size_t triangles, const std::vector<FrameTimes>& times,
                    double load_seconds, const Stopwatch& total) {
  const Core core = scene.render.core;
  double build = 0, render = 0;
  bool refitted = false;
  for (const FrameTimes& t : times)
    build += t.build, render += t.render, refitted = refitted || t.refitted;
  const std::string files =
      range.count() == 1 ? fmt::format("1 frame, {}", frame_file(args.output, range.first))
                         : fmt::format("{} frames, {} … {}", range.count(),
                                       frame_file(args.output, range.first),
                                       frame_file(args.output, range.last));
  fmt::print("wrote {} ({}×{}, {} core, {} shading; {} triangles)\n", files, scene.image.width,
             scene.image.height, name_of(core), name_of(scene.render.shading), triangles);
  fmt::print("  load {:.3f} s · BVH {:.3f} s a frame ({}) · render {:.4f} s a frame · "
             "total {:.3f} s\n",
             load_seconds, build / double(times.size()),
             refitted ? "refit" : core == Core::Raycast ? "rebuilt" : "none",
             render / double(times.size()), total.seconds());
}

}  // namespace

// The frames of an animated scene (or --frames of any scene), each written to its own file as
// soon as it is rendered (atomically, as every image), with a progress bar over the frames.
// The ray-cast core builds its BVH again each frame, or with --bvh-update refit refits it while
// the triangles stay the same (measured no faster with Embree 3.13: docs/performance.md,
// "Sequences: refit against rebuild"); the scanline core bins every frame anyway.
int run_sequence(const RenderArgs& args, const Scene& scene, double load_seconds,
                 const Stopwatch& total) {
  const FrameRange range = sequence_range(args, scene);
  check_frame_memory(estimate_frame_memory(scene, scene.render.core));
  agree({scene.image.width, scene.image.height, scene.render.spp, range.count(), "frames"}, true);
  std::size_t triangles = 0;
  const std::vector<FrameTimes> times =
      gather_frame_times(render_sequence(args, scene, range, triangles));
  if (!ranks().root()) return kExitOk;
  if (!args.stats.empty())
    write_sequence_stats(args, scene, range, triangles, times, load_seconds, total);
  if (!args.quiet) print_sequence(args, scene, range, triangles, times, load_seconds, total);
  return kExitOk;
}

// --distribute objects: the scene is read once without geometry, to weigh its objects by their
// triangles, then again with this rank's share loaded; the other ranks' objects are dropped.
Scene load_share(const RenderArgs& args) {
  const auto read = [&](const SceneLimits& limits) {
    return args.scene.empty() ? default_scene(limits) : load_scene(args.scene, limits);
  };
  if (is_model_file(args.scene))
    throw InputError(fmt::format("{}: --distribute objects shares a scene's objects; a model file "
                                 "is one object",
                                 args.scene));
  SceneLimits outline_limits;
  outline_limits.load_geometry = [](std::size_t) { return false; };
  const Scene outline = read(outline_limits);
  if (outline.camera.fit)
    throw InputError(fmt::format("{}: [camera] fit needs every object's bounds, which no rank "
                                 "has with --distribute objects: give the camera",
                                 outline.name));
  if (outline.animated() || !args.frames.empty())
    throw InputError(fmt::format("{}: --distribute objects renders a still; a sequence's frames "
                                 "are shared between the ranks without it",
                                 outline.name));
  // A rank sees only its own objects: what another rank's objects shadow it cannot know.
  if (outline.casts_shadows() || args.overrides.shadows)
    throw InputError(fmt::format("{}: --distribute objects cannot cast shadows (a rank has only "
                                 "its objects to cast them); share the tiles instead",
                                 outline.name));
  std::vector<double> weights;
  for (const Object& o : outline.objects) weights.push_back(o.triangles);
  const Ranks& mpi = ranks();
  const std::vector<int> owner = share_by_weight(weights, mpi.size);
  SceneLimits mine;
  mine.load_geometry = [&](std::size_t i) { return owner[i] == mpi.rank; };
  // Each rank reads other files: one may fail alone, and then all end with its message at the
  // next checkpoint (agree, ranks.h).
  Scene scene = read(mine);
  std::vector<Object> kept;
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    if (owner[i] == mpi.rank) kept.push_back(std::move(scene.objects[i]));
  scene.objects = std::move(kept);
  return scene;
}

// The process's peak resident memory: VmHWM, this program image's own high-water mark. (The
// rusage maximum is not: it is carried across exec, so a process started by a large parent —
// a test harness, an MPI launcher — reports the parent's pages from before the exec.)
double peak_memory_bytes() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return 1024.0 * std::strtod(line.c_str() + 6, nullptr);
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return 1024.0 * double(u.ru_maxrss);
}

namespace {

// The scene `read` gives, its overrides applied. --threads bounds the whole run — the readers
// that parse a file in parallel and the image writer too — and the scene's own [render] threads
// once it is read.
template <class Read>
Scene read_and_apply(const SceneOverrides& overrides, Read&& read) {
  if (overrides.threads && *overrides.threads > 0) omp_set_num_threads(*overrides.threads);
  Scene scene = read();
  apply(overrides, scene);
  omp_set_num_threads(resolve_threads(scene.render.threads));
  return scene;
}

// The scene a render reads (this rank's share with --distribute objects), its overrides applied,
// with the outputs checked first where they can be: a still's -o and --stats before the scene is
// read, and a frame number field in the name of a still refused.
Scene load_for_render(const RenderArgs& args) {
  const bool pattern = has_frame_field(args.output, "-o");
  const auto refuse_still_pattern = [&] {
    throw InputError(fmt::format("-o {}: a frame number in the name of a still; name the one "
                                 "file, or render frames with --frames",
                                 args.output));
  };
  // A model file is a still: its pattern is refused before it is loaded.
  if (pattern && args.frames.empty() && is_model_file(args.scene)) refuse_still_pattern();
  if (!pattern) check_outputs(args.output, true, args.stats);
  Scene scene = read_and_apply(args.overrides, [&] {
    return args.distribute == "objects" ? load_share(args) : load(args.scene, args.quiet);
  });
  if (pattern && !scene.animated() && args.frames.empty()) refuse_still_pattern();
  if (scene.render.core == Core::Reference) check_reference_scene(scene);
  return scene;
}

// A still's frame on every rank, and on rank 0 the whole image: under mpirun the ranks share the
// tiles, and rank 0 sums their images; or (--distribute objects) each renders its objects,
// keeping every sample with its depth, and rank 0 keeps the nearest of each sample and averages
// them into pixels.
Frame render_still(const RenderArgs& args, const Scene& scene, const PreparedScene& ps,
                   const Shape& shape) {
  const Ranks& mpi = ranks();
  const bool by_objects = args.distribute == "objects";
  SampleFilm film;
  FrameShare share;
  if (by_objects)
    share.film = &film;
  else
    share.part = mpi.rank, share.parts = mpi.size;
  const FrameOptions options = frame_options(scene, scene.render.core)
                                   .with_progress(!args.quiet && mpi.root())
                                   .with_repeat(args.repeat)
                                   .with_share(share);
  Frame frame;
  if (!by_objects) {
    frame = render_frame(ps, options);
    if (mpi.size > 1) sum_to_root(&frame.image.pixels[0].x, frame.image.pixels.size() * 3);
    return frame;
  }
  // A rank's share can be bad input that the others' is not (a mesh for the reference core).
  std::string error;
  try {
    frame = render_frame(ps, options);
  } catch (const InputError& e) {
    error = e.what();
  }
  agree(shape, true, error, kExitBadInput);
  const Stopwatch sw;
  nearest_to_root(film.samples.data(), film.samples.size());
  if (mpi.root()) frame.image = resolve_film(film, scene.render.threads);
  frame.render_seconds += sw.seconds();  // the composite is part of the frame
  return frame;
}

// Each rank's host, triangles and peak memory, on rank 0.
struct RankReport {
  std::vector<std::string> hosts;
  std::vector<double> triangles, peak_bytes;
};

RankReport gather_rank_report(std::size_t triangles) {
  const std::vector<double> per_rank = gather_to_root({double(triangles), peak_memory_bytes()});
  RankReport r;
  r.hosts = host_names();
  for (std::size_t i = 0; i + 2 <= per_rank.size(); i += 2)
    r.triangles.push_back(per_rank[i]), r.peak_bytes.push_back(per_rank[i + 1]);
  return r;
}

// The image and its stats, committed together: neither replaces an old file unless both were
// written whole. Sets the write and total seconds in `st`, as the image is written.
void write_still(const RenderArgs& args, const Frame& frame, RenderStats& st,
                 const FrameMemory& memory, const RankReport& ranks_seen, const Stopwatch& total) {
  const Stopwatch sw;
  OutputFile image_file(args.output);
  write_image(frame.image, image_file, WriteOptions{args.png_compression});
  image_file.finish();
  st.seconds.write = sw.seconds();
  st.seconds.total = total.seconds();
  if (args.stats.empty()) {
    image_file.commit();
    return;
  }
  nlohmann::ordered_json j = stats_json(st);
  // The frame's estimate (this rank's) beside the process's measured peak.
  j["memory"] = {{"estimated_bytes", memory.total()}, {"peak_bytes", peak_memory_bytes()}};
  const int size = ranks().size;
  if (size > 1) {
    j["distribute"] = args.distribute == "objects" ? "objects" : "tiles";
    j["ranks"] = nlohmann::ordered_json::array();
    for (std::size_t r = 0; r < std::size_t(size); ++r)
      j["ranks"].push_back({{"rank", r},
                            {"host", ranks_seen.hosts[r]},
                            {"triangles", std::size_t(ranks_seen.triangles[r])},
                            {"peak_bytes", ranks_seen.peak_bytes[r]}});
  }
  OutputFile stats_file(args.stats);
  stats_file.write(j.dump(2) + "\n");
  commit_together({&image_file, &stats_file});
}

void print_still(const RenderArgs& args, const RenderStats& st, const FrameMemory& memory,
                 const RankReport& ranks_seen) {
  fmt::print("wrote {} ({}×{}, {} spp; {} core, {} shading; {} triangles; {} threads)\n",
             args.output, st.width, st.height, st.spp, st.core, st.shading, st.triangles,
             st.threads);
  print_timings(st);
  fmt::print("  memory  estimated {}\n", memory.describe());
  const std::size_t size = std::size_t(ranks().size);
  for (std::size_t r = 0; r < size && size > 1; ++r)
    fmt::print("  rank {}  {}: {} triangles, peak {}\n", r, ranks_seen.hosts[r],
               std::size_t(ranks_seen.triangles[r]), human_bytes(ranks_seen.peak_bytes[r]));
}

}  // namespace

Frame render_scene(Scene& scene, int repeat, RenderStats& stats) {
  require("--repeat", range_problem(repeat, kRepeatRange), repeat);
  if (scene.render.core == Core::Reference) check_reference_scene(scene);
  if (scene.animated())
    throw InputError(fmt::format("{}: an animated scene is a sequence, not a still", scene.name));
  check_frame_memory(estimate_frame_memory(scene, scene.render.core));
  const Stopwatch sw;
  const PreparedScene ps = prepare_for(scene.render.core, scene);
  const double prepare_seconds = sw.seconds();
  const Frame frame =
      render_frame(ps, frame_options(scene, scene.render.core).with_repeat(repeat));
  stats = frame_stats(scene, ps, scene.render.core, frame);
  stats.seconds.prepare = prepare_seconds;
  return frame;
}

int run_render(const RenderArgs& args) {
  const Stopwatch total;
  Stopwatch sw;
  Scene scene = load_for_render(args);
  const double load_seconds = sw.seconds();
  if (scene.animated() || !args.frames.empty()) {
    check_output_path(frame_file(args.output, 0), "-o");
    if (!args.stats.empty()) check_output_file(args.stats, "--stats");
    return run_sequence(args, scene, load_seconds, total);
  }
  const FrameMemory memory = estimate_frame_memory(scene, scene.render.core);
  check_frame_memory(memory);

  sw = Stopwatch();
  // The triangle cores render from the prepared scene alone: the object-space meshes go as
  // soon as they are prepared (the reference core reads them).
  PreparedScene ps = prepare_for(scene.render.core, scene);
  // Every rank has read and prepared its scene: all go on to the collectives, or all stop.
  const bool by_objects = args.distribute == "objects";
  const Shape shape{scene.image.width, scene.image.height, scene.render.spp};
  agree(shape, !by_objects);
  // Each rank prepared part of the scene: the near plane is the whole scene's.
  if (by_objects)
    ps.camera = make_camera_frame(scene.camera, scene.image.width, scene.image.height,
                                  near_distance(scene.camera, union_of_bounds(bounds_of(ps.positions))));
  const double prepare_seconds = sw.seconds();

  const Frame frame = render_still(args, scene, ps, shape);
  const RankReport ranks_seen = gather_rank_report(ps.triangle_count());
  if (!ranks().root()) return kExitOk;
  RenderStats st = frame_stats(scene, ps, scene.render.core, frame);
  st.seconds.load = load_seconds;
  st.seconds.prepare = prepare_seconds;
  if (by_objects) {
    st.triangles = 0;
    for (const double t : ranks_seen.triangles) st.triangles += std::size_t(t);
  }
  write_still(args, frame, st, memory, ranks_seen, total);
  if (!args.quiet) print_still(args, st, memory, ranks_seen);
  return kExitOk;
}

namespace {

// compare's --stats: the metrics, the threshold and the verdict, and both cores' render stats.
// Identical images have an infinite PSNR, which JSON writes as null (nlohmann-json does).
nlohmann::ordered_json compare_json(const Comparison& c, bool has_visibility, double threshold,
                                    bool pass, const RenderStats& a, const RenderStats& b) {
  nlohmann::ordered_json j;
  j["rmse"] = c.rmse;
  j["psnr"] = c.psnr;
  j["max_error"] = c.max_error;
  j["max_at"] = {c.max_x, c.max_y};
  j["p99"] = c.p99;
  j["over_threshold"] = c.over_threshold;
  j["over_fraction"] = c.over_fraction;
  j["non_finite"] = c.non_finite;
  j["visibility_agreement"] =
      has_visibility ? nlohmann::ordered_json(c.visibility_agreement) : nlohmann::ordered_json();
  j["threshold"] = threshold;
  j["pass"] = pass;
  j["a"] = stats_json(a);
  j["b"] = stats_json(b);
  return j;
}

}  // namespace

namespace {

// Every argument checked as its flag is (rules.h): the Python module builds CompareArgs itself.
void check(const CompareArgs& args) {
  for (const auto& [flag, core] : {std::pair{"--a", &args.a}, {"--b", &args.b}})
    require(flag, choice_problem(*core, names_of<Core>()), *core);
  require("--fail", fail_problem(args.fail), args.fail);
  require("--failpercent", fail_percent_problem(args.fail_percent), args.fail_percent);
  if (args.diff_scale) require("--diff-scale", diff_scale_problem(*args.diff_scale), *args.diff_scale);
  require("--repeat", range_problem(args.repeat, kRepeatRange), args.repeat);
}

// compare's console report of figures `c` (and the shadows') between frames a and b.
void print_compare(const CompareArgs& args, const Scene& scene, const PreparedScene& ps,
                   const Frame& a, const Frame& b, const Comparison& c,
                   const ShadowComparison& shadows, bool has_visibility, double full_scale,
                   bool pass) {
  fmt::print("compare {}: {} vs {}, {} shading, {}×{}, {} spp, {} triangles\n", scene.name,
             args.a, args.b, name_of(scene.render.shading), ps.camera.width, ps.camera.height,
             ps.spp, ps.triangle_count());
  fmt::print("  frame   {} {:.4f} s · {} {:.4f} s · {}/{} = {:.2f}\n", args.a, a.render_seconds,
             args.b, b.render_seconds, args.b, args.a, b.render_seconds / a.render_seconds);
  fmt::print("  error   RMSE {:.3g} · PSNR {} · max {:.3g} at ({}, {})\n", c.rmse,
             std::isfinite(c.psnr) ? fmt::format("{:.1f} dB", c.psnr) : std::string("∞"),
             c.max_error, c.max_x, c.max_y);
  fmt::print("  over    {} pixels above {:.4g} ({:.4f} %, {:.4f} % allowed)\n", c.over_threshold,
             args.fail, 100.0 * c.over_fraction, args.fail_percent);
  if (c.non_finite > 0)
    fmt::print("  not finite {} pixels (NaN or infinite in either image): FAIL whatever the "
               "threshold\n",
               c.non_finite);
  if (has_visibility)
    fmt::print("  agree   {:.4f} % of samples see the same triangle\n",
               100.0 * c.visibility_agreement);
  else
    fmt::print("  agree   — (the reference core sees surfaces, not triangles)\n");
  const int shadow_lights = ps.lighting.shadow_lights;
  if (shadow_lights > 0)
    fmt::print("  shadows {:.4f} % of the samples both hit see the shadowing light{} "
               "differently ({} of {})\n",
               100.0 * shadows.fraction(), shadow_lights == 1 ? "" : "s", shadows.differ,
               shadows.samples);
  if (!args.output.empty())
    fmt::print("  wrote   {} (heat map, white = {:.3g})\n", args.output, full_scale);
  fmt::print("  {}\n", pass ? "PASS" : "FAIL");
}

}  // namespace

int run_compare(const CompareArgs& args) {
  check(args);
  const Stopwatch total;
  check_outputs(args.output, false, args.stats);
  Stopwatch sw;
  Scene scene = read_and_apply(args.overrides, [&] {
    return still_of(args.loaded ? *args.loaded : load(args.scene, args.quiet), args.frame);
  });
  const Core core_a = pick<Core>(args.a), core_b = pick<Core>(args.b);
  const double load_seconds = sw.seconds();
  for (Core c : {core_a, core_b})
    if (c == Core::Reference) check_reference_scene(scene);
  // Both cores' frames are kept: the larger core's estimate, with two framebuffers.
  const FrameMemory ma = estimate_frame_memory(scene, core_a, true, 2),
                    mb = estimate_frame_memory(scene, core_b, true, 2);
  check_frame_memory(ma.total() >= mb.total() ? ma : mb);

  sw = Stopwatch();
  const PreparedScene ps = prepare(scene);
  const double prepare_seconds = sw.seconds();

  const auto options = [&](Core core) {
    return frame_options(scene, core)
        .with_progress(!args.quiet)
        .with_prims(true)
        .with_shadows(true)
        .with_repeat(args.repeat);
  };
  const Frame a = render_frame(ps, options(core_a));
  const Frame b = render_frame(ps, options(core_b));
  const Comparison c = compare_images(a.image, b.image, args.fail, a.prims, b.prims);
  const int shadow_lights = ps.lighting.shadow_lights;
  const ShadowComparison shadows = compare_shadows(a.shadows, b.shadows, shadow_lights);
  // A pixel that is not a number is never an agreement, whatever --failpercent allows.
  const bool pass = c.non_finite == 0 && c.over_fraction * 100.0 <= args.fail_percent;
  const double full_scale =
      args.diff_scale ? *args.diff_scale : std::max(c.max_error, args.fail);

  // The heat map and the stats are committed together, as render's image and stats are.
  std::vector<std::unique_ptr<OutputFile>> files;
  if (!args.output.empty()) {
    files.push_back(std::make_unique<OutputFile>(args.output));
    write_image(error_heat_map(a.image, b.image, full_scale), *files.back());
  }

  RenderStats sa = frame_stats(scene, ps, core_a, a), sb = frame_stats(scene, ps, core_b, b);
  for (RenderStats* st : {&sa, &sb}) {
    st->seconds.load = load_seconds;
    st->seconds.prepare = prepare_seconds;
  }
  for (RenderStats* st : {&sa, &sb})
    st->seconds.total = st->seconds.load + st->seconds.prepare + st->seconds.build +
                        st->seconds.setup + st->seconds.render;
  // The reference core sees surfaces, not triangles: there is no visibility to compare.
  const bool has_visibility = !a.prims.empty() && !b.prims.empty();
  if (!args.stats.empty()) {
    files.push_back(std::make_unique<OutputFile>(args.stats));
    nlohmann::ordered_json j = compare_json(c, has_visibility, args.fail, pass, sa, sb);
    j["shadow_disagreement"] = shadow_lights > 0 ? nlohmann::ordered_json(shadows.fraction())
                                                 : nlohmann::ordered_json();
    files.back()->write(j.dump(2) + "\n");
  }
  std::vector<OutputFile*> to_commit;
  for (auto& f : files) to_commit.push_back(f.get());
  commit_together(to_commit);
  if (!args.quiet)
    print_compare(args, scene, ps, a, b, c, shadows, has_visibility, full_scale, pass);
  return pass ? kExitOk : kExitCompareFailed;
}

// Which normals an object's vertices get, as `info` says it.
std::string describe_normals(const Object& o) {
  const std::string why = o.normals_why.empty() ? "" : " (" + o.normals_why + ")";
  switch (o.normals) {
    case NormalSource::File:
      return "from the file";
    case NormalSource::Exact:
      return "exact (the shape's)";
    case NormalSource::Area:
      return "averaged by area";
    case NormalSource::Angle:
      return "averaged by angle";
    default:
      return (o.crease_deg < 180.0 ? fmt::format("averaged (the notes' rule), crease {}°",
                                                 o.crease_deg)
                                   : std::string("averaged (the notes' rule)")) +
             why;
  }
}

// The file's materials and textures an object renders with, as `info` says it.
std::string describe_materials(const Object& o) {
  if (o.material >= 0 || o.mesh.materials.empty()) return "";
  std::size_t textured = 0;
  for (const auto& t : o.mesh.textures) textured += bool(t);
  return fmt::format("; {} material{} from the file{}", o.mesh.materials.size(),
                     o.mesh.materials.size() == 1 ? "" : "s",
                     textured ? fmt::format(", {} textured", textured) : std::string());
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
  Scene scene = load(args.scene, true);
  apply(args.overrides, scene);
  fmt::print("scene      {}\n", scene.name);
  fmt::print("image      {}×{}, {} spp; {} core, {} shading, {} specular, {}\n", scene.image.width,
             scene.image.height, scene.render.spp, name_of(scene.render.core),
             name_of(scene.render.shading), name_of(scene.render.specular),
             scene.render.two_sided ? "two-sided" : "one-sided");
  const CameraDesc& c = scene.camera;
  fmt::print("camera     eye ({:.6g}, {:.6g}, {:.6g}) → look_at ({:.6g}, {:.6g}, {:.6g}), fov_y {}°{}\n",
             c.eye.x, c.eye.y, c.eye.z, c.look_at.x, c.look_at.y, c.look_at.z, c.fov_y_deg,
             c.fit ? " (fitted to the bounds)" : "");
  print_animation(scene);
  fmt::print("lights     {}\n", scene.lights.size());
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
  fmt::print("objects    {}\n", scene.objects.size());
  WorldBounds all;
  std::size_t degenerate = 0;
  for (const Object& o : scene.objects) {
    const WorldBounds b = world_bounds(o);
    const glm::dvec3 olo = b.lo, ohi = b.hi;
    all.add(b);
    degenerate += o.mesh.degenerate;
    fmt::print(
        "  {}: {} triangles, {} vertices, bounds ({:.4g}, {:.4g}, {:.4g}) – ({:.4g}, {:.4g}, "
        "{:.4g}); normals {}{}\n",
        o.label, o.mesh.triangle_count(), o.mesh.positions.size(), olo.x, olo.y, olo.z, ohi.x,
        ohi.y, ohi.z, describe_normals(o), describe_materials(o));
    if (o.mesh.degenerate)
      fmt::print("    warning: {} degenerate (zero-area) triangles skipped\n", o.mesh.degenerate);
  }
  fmt::print("triangles  {}\n", scene.triangle_count());
  fmt::print("memory     estimated {} for a frame with the {} core; {} available\n",
             estimate_frame_memory(scene, scene.render.core).describe(),
             name_of(scene.render.core), human_bytes(double(available_memory())));
  if (!scene.objects.empty())
    fmt::print("bounds     ({:.4g}, {:.4g}, {:.4g}) – ({:.4g}, {:.4g}, {:.4g})\n", all.lo.x,
               all.lo.y, all.lo.z, all.hi.x, all.hi.y, all.hi.z);
  std::vector<std::string> warnings = scene.warnings;
  if (degenerate) warnings.push_back(fmt::format("{} degenerate triangles skipped", degenerate));
  fmt::print("warnings   {}\n", warnings.empty() ? std::string("none")
                                                  : fmt::format("{}", warnings.size()));
  for (const std::string& w : warnings) fmt::print("  {}\n", printable(w));
  return kExitOk;
}

void print_warnings(const Scene& scene) {
  if (!ranks().root()) return;
  for (const std::string& w : scene.warnings)
    fmt::print(stderr, "shadelab: warning: {}\n", printable(w));
}

}  // namespace shadelab::cli
