#include "app/still.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/ranks.h"
#include "app/rules.h"
#include "base/progress.h"
#include "base/share.h"
#include "base/stopwatch.h"
#include "cores/registry.h"
#include "frame/film.h"
#include "frame/frame_renderer.h"
#include "shadelab/error.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/transform.h"

namespace shadelab::app {

namespace {

RankReport gather_rank_report(std::size_t triangles) {
  const std::vector<double> per_rank = gather_to_root({double(triangles), peak_memory_bytes()});
  RankReport r;
  r.hosts = host_names();
  for (std::size_t i = 0; i + 2 <= per_rank.size(); i += 2)
    r.triangles.push_back(per_rank[i]), r.peak_bytes.push_back(per_rank[i + 1]);
  return r;
}

// A still's frame on every rank, and on rank 0 the whole image: under mpirun the ranks share the
// tiles, and rank 0 sums their images; or (by objects) each renders its objects, keeping every
// sample with its depth, and rank 0 keeps the nearest of each sample and averages them into
// pixels.
Frame render_shared(const SceneFile& file, const PreparedScene& ps, const StillOptions& o,
                    const Shape& shape) {
  const Ranks& mpi = ranks();
  SampleFilm film;
  FrameShare share;
  if (o.by_objects)
    share.film = &film;
  else
    share.part = mpi.rank, share.parts = mpi.size;
  const FrameOptions options = frame_options(file, file.render.core)
                                   .with_progress(o.progress && mpi.root())
                                   .with_watch(mpi.root() ? o.watch : ProgressWatch())
                                   .with_repeat(o.repeat)
                                   .with_share(share);
  Frame frame;
  if (!o.by_objects) {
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
  if (mpi.root()) frame.image = resolve_film(film, file.render.threads);
  frame.render_seconds += sw.seconds();  // the composite is part of the frame
  return frame;
}

}  // namespace

RenderStats frame_stats(const SceneFile& file, const PreparedScene& ps, Core core, const Frame& f) {
  RenderStats st;
  st.scene = file.scene.name;
  st.core = name_of(core);
  st.shading = name_of(file.render.shading);
  st.specular = name_of(file.render.specular);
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

FrameOptions frame_options(const SceneFile& file, Core core) {
  return FrameOptions()
      .with_core(core)
      .with_interp(file.render.interp)
      .with_threads(file.render.threads)
      .with_scene(&file.scene)
      .with_bvh(file.render.bvh_quality);
}

void check_core(const Scene& scene, Core core) {
  core_row(core).check(scene);
}

SceneFile load_share(const std::string& path, bool sequence, bool shadows,
                     const WarningSink& warn) {
  const auto read = [&](const SceneLimits& limits) {
    return path.empty() ? default_scene(limits) : load_scene(path, limits);
  };
  if (is_model_file(path))
    throw InputError(
        fmt::format("{}: --distribute objects shares a scene's objects; a model file "
                    "is one object",
                    path));
  SceneLimits outline_limits;
  outline_limits.load_geometry = [](std::size_t) { return false; };
  const Scene outline = read(outline_limits).scene;
  if (outline.camera.fit)
    throw InputError(
        fmt::format("{}: [camera] fit needs every object's bounds, which no rank "
                    "has with --distribute objects: give the camera",
                    outline.name));
  if (outline.animated() || sequence)
    throw InputError(
        fmt::format("{}: --distribute objects renders a still; a sequence's frames "
                    "are shared between the ranks without it",
                    outline.name));
  // A rank sees only its own objects: what another rank's objects shadow it cannot know.
  if (outline.casts_shadows() || shadows)
    throw InputError(
        fmt::format("{}: --distribute objects cannot cast shadows (a rank has only "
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
  SceneFile file = read(mine);
  Scene& scene = file.scene;
  if (warn)
    for (const std::string& w : scene.warnings) warn(w);
  std::vector<Object> kept;
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    if (owner[i] == mpi.rank) kept.push_back(std::move(scene.objects[i]));
  scene.objects = std::move(kept);
  return file;
}

// VmHWM, this program image's own high-water mark. (The rusage maximum is not: it is carried
// across exec, so a process started by a large parent — a test harness, an MPI launcher —
// reports the parent's pages from before the exec.)
double peak_memory_bytes() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return 1024.0 * std::strtod(line.c_str() + 6, nullptr);
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return 1024.0 * double(u.ru_maxrss);
}

Still render_still(SceneFile& file, const StillOptions& options) {
  Scene& scene = file.scene;
  const RenderOptions& render = file.render;
  require("--repeat", range_problem(options.repeat, kRepeatRange), options.repeat);
  check_core(scene, render.core);
  if (scene.animated())
    throw InputError(fmt::format("{}: an animated scene is a sequence, not a still", scene.name));
  Still still;
  still.by_objects = options.by_objects;
  still.memory = estimate_frame_memory(scene, render, render.core);
  check_frame_memory(still.memory);

  const Stopwatch sw;
  PreparedScene ps = prepare_for(render.core, scene, render);
  // Every rank has read and prepared its scene: all go on to the collectives, or all stop.
  const Shape shape{scene.image.width, scene.image.height, render.spp};
  agree(shape, !options.by_objects);
  // Each rank prepared part of the scene: the near plane is the whole scene's.
  if (options.by_objects)
    ps.camera =
        make_camera_frame(scene.camera, scene.image.width, scene.image.height,
                          near_distance(scene.camera, union_of_bounds(bounds_of(ps.positions))));
  const double prepare_seconds = sw.seconds();

  still.frame = render_shared(file, ps, options, shape);
  still.ranks = gather_rank_report(ps.triangle_count());
  still.stats = frame_stats(file, ps, render.core, still.frame);
  still.stats.seconds.prepare = prepare_seconds;
  if (options.by_objects && ranks().root()) {
    still.stats.triangles = 0;
    for (const double t : still.ranks.triangles) still.stats.triangles += std::size_t(t);
  }
  return still;
}

std::string still_json(const Still& still) {
  nlohmann::ordered_json j = stats_json(still.stats);
  // The frame's estimate (this rank's) beside the process's measured peak.
  j["memory"] = {{"estimated_bytes", still.memory.total()}, {"peak_bytes", peak_memory_bytes()}};
  const int size = ranks().size;
  if (size > 1) {
    j["distribute"] = still.by_objects ? "objects" : "tiles";
    j["ranks"] = nlohmann::ordered_json::array();
    for (std::size_t r = 0; r < std::size_t(size); ++r)
      j["ranks"].push_back({{"rank", r},
                            {"host", still.ranks.hosts[r]},
                            {"triangles", std::size_t(still.ranks.triangles[r])},
                            {"peak_bytes", still.ranks.peak_bytes[r]}});
  }
  return j.dump(2) + "\n";
}

namespace {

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

// This rank's frames of `range`, each handed to `sink` as soon as it is rendered.
std::vector<FrameTimes> render_my_frames(const SceneFile& file, const FrameRange& range, bool refit,
                                         bool show_progress, const FrameSink& sink,
                                         std::size_t& triangles) {
  const Core core = file.render.core;
  const Ranks& mpi = ranks();
  std::vector<FrameTimes> times;
  SharedCounter next_frame;
  Progress bar(
      fmt::format("{} frames", range.count()),
      std::size_t(mpi.size > 1 ? (range.count() + mpi.size - 1) / mpi.size : range.count()),
      show_progress && mpi.root());
  PreparedScene ps;  // at one address for the whole sequence: the BVH reads its positions
  std::unique_ptr<FrameRenderer> renderer;
  FrameOptions options = frame_options(file, core).with_movable(refit);
  for (int f; (f = range.first + int(next_frame.next())) <= range.last;) {
    FrameTimes t;
    t.frame = f, t.rank = mpi.rank;
    Stopwatch sw;
    Scene frame = scene_at_frame(file.scene, f);
    PreparedScene next = prepare_for(core, frame, file.render);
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
    sink(f, renderer->image());
    t.write = sw.seconds();
    times.push_back(t);
    bar.tick();
  }
  bar.done();
  triangles = ps.triangle_count();
  return times;
}

}  // namespace

Sequence render_sequence(const SceneFile& file, const FrameRange& range, bool refit, bool progress,
                         const FrameSink& sink) {
  const Scene& scene = file.scene;
  const RenderOptions& render = file.render;
  check_core(scene, render.core);
  check_frame_memory(estimate_frame_memory(scene, render, render.core));
  agree({scene.image.width, scene.image.height, render.spp, range.count(), "frames"}, true);
  Sequence seq;
  seq.range = range;
  seq.core = name_of(render.core), seq.shading = name_of(render.shading);
  seq.bvh_update = core_row(render.core).bvh ? (refit ? "refit" : "rebuild") : "none";
  seq.times =
      gather_frame_times(render_my_frames(file, range, refit, progress, sink, seq.triangles));
  return seq;
}

std::string sequence_json(const SceneFile& file, const Sequence& seq, double load_seconds,
                          double total_seconds) {
  const Scene& scene = file.scene;
  nlohmann::ordered_json j;
  j["scene"] = scene.name;
  j["core"] = seq.core;
  j["shading"] = seq.shading;
  j["width"] = scene.image.width;
  j["height"] = scene.image.height;
  j["spp"] = file.render.spp;
  j["triangles"] = seq.triangles;
  j["frames"] = scene.animation.frames;
  j["first"] = seq.range.first;
  j["last"] = seq.range.last;
  j["bvh_update"] = seq.bvh_update;
  j["seconds"] = {{"load", load_seconds}, {"total", total_seconds}};
  nlohmann::ordered_json per_frame = nlohmann::ordered_json::array();
  for (const FrameTimes& t : seq.times)
    per_frame.push_back({{"frame", t.frame},
                         {"rank", t.rank},
                         {"prepare", t.prepare},
                         {"build", t.build},
                         {"refit", t.refitted},
                         {"render", t.render},
                         {"write", t.write}});
  j["ranks"] = ranks().size;
  j["per_frame"] = per_frame;
  return j.dump(2) + "\n";
}

}  // namespace shadelab::app
