#include "app/sweep.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/overrides.h"
#include "app/ranks.h"
#include "app/rules.h"
#include "app/still.h"
#include "base/parallel.h"
#include "base/progress.h"
#include "cores/registry.h"
#include "frame/frame_renderer.h"
#include "scene/animation.h"
#include "shadelab/error.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/shapes.h"

namespace shadelab::app {

namespace {

// Errors against the reference over the pixels `mask` selects (all when null). Identical
// images' PSNR is infinite: "inf" in the CSV, null in the JSON.
SweepErrors errors_of(const Image& image, const Image& reference,
                      const std::vector<std::uint8_t>* mask) {
  const Comparison c = compare_images(image, reference, 1.0 / 255.0, {}, {}, mask);
  return {c.rmse, c.psnr, c.max_error, c.p99};
}

nlohmann::ordered_json run_json(const SweepRun& r) {
  const auto err = [](const SweepErrors& e) {
    return nlohmann::ordered_json{
        {"rmse", e.rmse}, {"psnr", e.psnr}, {"max", e.max}, {"p99", e.p99}};
  };
  return {{"tessellation", r.c.tessellation},
          {"shading", name_of(r.c.shading)},
          {"core", name_of(r.c.core)},
          {"interp", name_of(r.c.interp)},
          {"spp", r.c.spp},
          {"shadow_map", r.c.shadow_map},
          {"triangles", r.triangles},
          {"seconds", r.seconds},
          {"seconds_min", r.seconds_min},
          {"seconds_max", r.seconds_max},
          {"rmse", r.all.rmse},
          {"rmse_interior", r.interior.rmse},
          {"all", err(r.all)},
          {"interior", err(r.interior)},
          {"rank", r.rank},
          {"host", r.host}};
}

// The reference's image of the true surfaces, and for each pixel the object all its samples hit
// (−1: a miss, or several objects).
struct ReferenceImage {
  Image image;
  std::vector<int> objects;
  double seconds = 0;
};

// Under mpirun the ranks share its tiles, and every rank gets the whole image.
ReferenceImage render_reference(const PreparedScene& ps, const FrameOptions& options,
                                bool show_progress, const ProgressWatch& watch = {}) {
  const int w = ps.camera.width, h = ps.camera.height, spp = ps.spp;
  const Ranks& mpi = ranks();
  FrameShare share;
  share.part = mpi.rank, share.parts = mpi.size;
  FrameRenderer renderer(ps, FrameOptions(options).with_share(share), false);
  std::vector<std::uint32_t> seen(std::size_t(w) * h * spp, kMiss);  // another rank's: a miss
  Progress progress("reference", tile_count(w, h, renderer.tile_size()), show_progress, watch);
  ReferenceImage r;
  r.seconds = renderer.render(progress, seen.data());
  r.image = renderer.take_image();
  r.objects.assign(std::size_t(w) * h, -1);
  for (std::size_t p = 0; p < r.objects.size(); ++p) {
    const std::uint32_t first = seen[p * spp];
    bool one = first != kMiss;
    for (int s = 1; s < spp && one; ++s) one = seen[p * spp + s] == first;
    r.objects[p] = one ? int(first) : -1;
  }
  // Each pixel is one rank's; the others' are 0 (colour) and −1 (object).
  sum_everywhere(&r.image.pixels[0].x, r.image.pixels.size() * 3);
  max_everywhere(r.objects.data(), r.objects.size());
  return r;
}

template <class E>
std::vector<E> values_named(const std::vector<std::string>& names) {
  std::vector<E> out;
  for (const std::string& n : names)
    if (const std::optional<E> e = from_name<E>(n)) out.push_back(*e);  // the rules checked them
  return out;
}

// Every rank's runs on rank 0, in the combinations' order, each naming the rank and host that
// timed it (the others get none). `taken`: the combination each of this rank's runs measured.
std::vector<SweepRun> gather_runs(std::vector<SweepRun> runs, const std::vector<std::size_t>& taken,
                                  const std::vector<SweepCombination>& combos) {
  const Ranks& mpi = ranks();
  const std::vector<std::string> hosts = host_names();
  if (mpi.size == 1) {
    for (SweepRun& r : runs) r.host = hosts.front();
    return runs;
  }
  // Rank 0 gets each run as numbers: its combination, the rank, the triangles, the times and
  // the eight errors.
  constexpr std::size_t kFields = 14;
  std::vector<double> rows;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const SweepRun& r = runs[k];
    rows.insert(rows.end(),
                {double(taken[k]), double(mpi.rank), double(r.triangles), r.seconds, r.all.rmse,
                 r.all.psnr, r.all.max, r.all.p99, r.interior.rmse, r.interior.psnr, r.interior.max,
                 r.interior.p99, r.seconds_min, r.seconds_max});
  }
  rows = gather_to_root(rows);
  if (!mpi.root()) return {};
  std::vector<SweepRun> all(combos.size());
  for (std::size_t at = 0; at + kFields <= rows.size(); at += kFields) {
    const double* v = rows.data() + at;
    SweepRun& r = all[std::size_t(v[0])];
    r.c = combos[std::size_t(v[0])];
    r.rank = int(v[1]);
    r.host = hosts[std::size_t(r.rank)];
    r.triangles = std::size_t(v[2]);
    r.seconds = v[3];
    r.all = {v[4], v[5], v[6], v[7]};
    r.interior = {v[8], v[9], v[10], v[11]};
    r.seconds_min = v[12], r.seconds_max = v[13];
  }
  return all;
}

// The render options of combination `c` of a sweep of a scene file with `base`: its shading
// mode, its samples and, for a core with shadow maps, its map size (0: the file's). The one
// place a run's knobs are set, for its memory estimate and its frames alike.
RenderOptions run_options(RenderOptions base, const SweepCombination& c) {
  base.shading = c.shading;
  base.spp = c.spp;
  if (c.shadow_map) base.shadow_map = c.shadow_map;
  return base;
}

// Renders every combination and measures it against the reference. Under mpirun each rank takes
// the next combination from a counter on rank 0, and rank 0 gets every run, in the
// combinations' order, each naming the rank and host that timed it (the others get none).
std::vector<SweepRun> measure_runs(const SceneFile& file,
                                   const std::vector<SweepCombination>& combos,
                                   const ReferenceImage& reference, int repeat, bool progress_bar,
                                   const ProgressWatch& watch) {
  const Ranks& mpi = ranks();
  const std::size_t share = (combos.size() + std::size_t(mpi.size) - 1) / std::size_t(mpi.size);
  Progress progress("sweep", share * std::size_t(repeat), progress_bar && mpi.root(),
                    mpi.root() ? watch : ProgressWatch());
  std::vector<SweepRun> runs;
  std::vector<std::size_t> taken;
  int prepared_t = -1;
  ShadingMode prepared_mode = ShadingMode::Flat;
  PreparedScene ps;
  SharedCounter next_run;
  for (std::size_t i; (i = std::size_t(next_run.next())) < combos.size();) {
    const SweepCombination& c = combos[i];
    taken.push_back(i);
    const RenderOptions options = run_options(file.render, c);
    if (c.tessellation != prepared_t || c.shading != prepared_mode) {
      Scene s = file.scene;
      for (Object& o : s.objects) retessellate(o, c.tessellation);
      ps = prepare(s, options);
      prepared_t = c.tessellation, prepared_mode = c.shading;
    }
    // A run of the same mesh and mode: its own knobs, as prepare sets them from its options.
    ps.spp = options.spp;
    ps.shadow_maps = shadow_map_settings(options);
    std::vector<double> times;
    std::vector<std::uint32_t> prims(std::size_t(ps.camera.width) * ps.camera.height * c.spp);
    FrameRenderer renderer(
        ps, FrameOptions().with_core(c.core).with_interp(c.interp).with_threads(options.threads),
        true);
    for (int r = 0; r < repeat; ++r) {
      times.push_back(renderer.render(r + 1 == repeat ? prims.data() : nullptr));
      progress.tick();
    }
    const std::vector<std::uint8_t> interior =
        interior_mask(reference.objects, prims, c.spp, ps.object_first);
    SweepRun run;
    run.c = c, run.triangles = ps.triangle_count(), run.seconds = median(times);
    run.seconds_min = *std::min_element(times.begin(), times.end());
    run.seconds_max = *std::max_element(times.begin(), times.end());
    run.all = errors_of(renderer.image(), reference.image, nullptr);
    run.interior = errors_of(renderer.image(), reference.image, &interior);
    run.rank = mpi.rank;
    runs.push_back(run);
  }
  progress.done();
  return gather_runs(std::move(runs), taken, combos);
}

// The analysis: the Pareto front, each mode's fitted convergence order (the ray-cast core at
// the most samples, interior RMSE against tessellation), and the equal-time winners.
void analyse(SweepReport& r, const std::vector<ShadingMode>& shadings, int top_spp) {
  r.pareto = pareto_front(r.runs);
  for (ShadingMode m : shadings) {
    std::vector<std::pair<double, double>> pts;
    for (const SweepRun& run : r.runs)
      if (run.c.core == Core::Raycast && run.c.shading == m && run.c.spp == top_spp)
        pts.emplace_back(run.c.tessellation, run.interior.rmse);
    r.orders.emplace_back(name_of(m), convergence_order(pts));
  }
  r.winners = equal_time_winners(r.runs, {0.010, 0.030, 0.100});
}

// Before anything is rendered: the runs' count within kMaxSweepRuns, each tessellation's
// shapes within the scene's triangle limit, and the larger of the reference's frame and the
// largest run's (with the reference's image kept beside it) within the memory available (exit 3
// with the breakdown, as render's).
void check_sweep(const SceneFile& file, const std::vector<SweepCombination>& combos,
                 const SweepOptions& args) {
  const Scene& scene = file.scene;
  if (combos.size() > kMaxSweepRuns)
    throw InputError(
        fmt::format("the sweep's lists make {} runs (tessellations × shadings × "
                    "cores × spp × interpolations × shadow maps), more than the {} "
                    "a sweep may have",
                    combos.size(), kMaxSweepRuns));
  check_core(scene, Core::Reference);
  const std::uint64_t pixels = std::uint64_t(scene.image.width) * scene.image.height;
  // The reference's image, its object a pixel, and (while it renders) each sample's object.
  const std::uint64_t kept = pixels * (12 + 4);
  Scene settings = scene;  // the image and lights alone: the sizes come from `size`
  settings.objects.clear();
  FrameMemory largest = estimate_frame_memory(scene, file.render, Core::Reference);
  largest.prims += pixels * 4 * std::uint64_t(args.reference_spp);
  const SceneLimits limits;
  const SceneSize loaded = scene_size(scene);
  int sized_t = -1;
  SceneSize size;
  for (const SweepCombination& c : combos) {
    if (c.tessellation != sized_t) {  // the combinations come tessellation by tessellation
      size = loaded;
      size.triangles = size.vertices = 0;
      for (const Object& o : scene.objects) {
        AnalyticShape shape = o.shape;
        const bool redone = set_resolution(shape, c.tessellation);
        const double n = redone ? shape_triangles(shape) : double(o.mesh.triangle_count());
        if (n > limits.max_generated_triangles)
          throw InputError(
              fmt::format("--tessellation {}: {} would have {:.3g} triangles, more "
                          "than the {:.3g} a shape may have",
                          c.tessellation, o.label, n, limits.max_generated_triangles));
        size.triangles += std::uint64_t(n);
        size.vertices +=
            redone ? std::uint64_t(n) : o.mesh.positions.size() + o.mesh.normals.size();
      }
      sized_t = c.tessellation;
    }
    FrameMemory m =
        estimate_frame_memory(settings, run_options(file.render, c), size, c.core, true);
    m.image += kept;
    if (m.total() > largest.total()) largest = m;
  }
  check_frame_memory(largest);
}

// The scanline core's map sizes: --shadow-map's, or the scene's own when its lights cast
// shadows; none for a scene whose lights cast none (which refuses --shadow-map).
std::vector<int> shadow_map_sizes(const SceneFile& file, const SweepOptions& args) {
  const Scene& scene = file.scene;
  const bool casting = scene.casts_shadows();
  if (!args.shadow_maps.empty() && !casting)
    throw InputError(
        fmt::format("{}: --shadow-map: no light of the scene casts shadows (a light "
                    "with shadows = true)",
                    scene.name));
  if (!args.shadow_maps.empty()) return args.shadow_maps;
  return casting ? std::vector<int>{file.render.shadow_map} : std::vector<int>{};
}

}  // namespace

// Every argument checked as its flag is (rules.h): the Python module builds SweepOptions itself.
void check(const SweepOptions& args) {
  const auto each = [](const char* flag, const auto& list, auto rule) {
    if (list.empty()) throw InputError(fmt::format("{}: an empty list", flag));
    for (const auto& v : list) require(flag, rule(v), v);
  };
  each("--tessellation", args.tessellations,
       [](long long t) { return range_problem(t, kTessellationRange); });
  each("--shading", args.shadings,
       [](const std::string& v) { return choice_problem(v, names_of<ShadingMode>()); });
  each("--core", args.cores,
       [](const std::string& v) { return choice_problem(v, triangle_core_names()); });
  each("--spp", args.spps, spp_rule);
  each("--interp", args.interps,
       [](const std::string& v) { return choice_problem(v, names_of<Interp>()); });
  for (int m : args.shadow_maps) require("--shadow-map", range_problem(m, kShadowMapRange), m);
  require("--reference-spp", spp_rule(args.reference_spp), args.reference_spp);
  require("--repeat", range_problem(args.repeat, kSweepRepeatRange), args.repeat);
  for (const auto& [flag, v] : {std::pair{"--width", args.width}, {"--height", args.height}})
    if (v) require(flag, range_problem(*v, kImageSideRange), *v);
  if (args.threads)
    require("--threads", range_problem(*args.threads, kThreadsRange), *args.threads);
}

SweepPlan plan_sweep(const SceneFile& file, const SweepOptions& args) {
  const Scene& loaded = file.scene;
  check(args);
  if (is_model_file(loaded.name) && loaded.light_rig)
    throw InputError(
        fmt::format("{}: a sweep measures tessellations against true surfaces, and "
                    "a model file has none (sweep a scene of shapes)",
                    loaded.name));
  for (const Object& o : loaded.objects)
    if (!o.morph_to.empty())
      throw InputError(fmt::format("{}: {} morphs: a blend has no true surface to sweep against",
                                   loaded.name, o.label));
  if (args.threads && *args.threads > 0) set_default_threads(*args.threads);  // the whole run
  SweepPlan plan;
  plan.file = {still_of(loaded, args.frame), file.render};
  Scene& scene = plan.file.scene;
  if (args.width) scene.image.width = *args.width;
  if (args.height) scene.image.height = *args.height;
  if (args.width || args.height) frame_scene(scene);  // a fitted camera, at the final size
  if (args.threads) plan.file.render.threads = *args.threads;
  plan.shadings = values_named<ShadingMode>(args.shadings);
  plan.combos = sweep_combinations(
      args.tessellations, plan.shadings, values_named<Core>(args.cores),
      values_named<Interp>(args.interps), args.spps, shadow_map_sizes(plan.file, args));
  check_sweep(plan.file, plan.combos, args);
  return plan;
}

SweepResult run_sweep(const SweepPlan& plan, const SweepOptions& args) {
  const std::vector<SweepCombination>& combos = plan.combos;
  const Scene& scene = plan.file.scene;
  // Every rank has read its scene and checked the sweep: all go on to share it, or all stop.
  agree({scene.image.width, scene.image.height, args.reference_spp,
         static_cast<long long>(combos.size()), "runs"},
        true);

  // The reference, at --reference-spp, and at a quarter of it to show that it has converged.
  RenderOptions flat = plan.file.render;  // the reference's exact normals: no mode's arrays
  flat.shading = ShadingMode::Flat;
  PreparedScene ref_ps = prepare(scene, flat);
  const int threads = flat.threads;
  const FrameOptions ref_options = FrameOptions()
                                       .with_core(Core::Reference)
                                       .with_threads(threads)
                                       .with_prims(true)
                                       .with_scene(&scene);
  ref_ps.spp = args.reference_spp;
  const ReferenceImage reference =
      render_reference(ref_ps, ref_options, args.progress && ranks().root(),
                       ranks().root() ? args.watch : ProgressWatch());
  const double ref_seconds = reference.seconds;
  const int quarter_spp = std::max(1, args.reference_spp / 4);
  ref_ps.spp = quarter_spp;
  const Image ref_quarter = render_reference(ref_ps, ref_options, false).image;
  const Comparison convergence = compare_images(ref_quarter, reference.image, 1.0 / 255.0);

  std::vector<SweepRun> runs =
      measure_runs(plan.file, combos, reference, args.repeat, args.progress, args.watch);
  SweepResult result{SweepReport{scene.name, ref_ps.camera.width, ref_ps.camera.height,
                                 resolve_threads(threads), args.repeat, args.reference_spp,
                                 ref_seconds, quarter_spp, convergence, std::move(runs)},
                     reference.image};
  if (!ranks().root()) return result;  // rank 0 has the runs
  SweepReport& report = result.report;
  const int top_spp = *std::max_element(args.spps.begin(), args.spps.end());
  analyse(report, plan.shadings, top_spp);
  report.noise = sweep_noise(report.runs);
  return result;
}

std::string sweep_csv(const SweepReport& r) {
  std::string csv =
      "tessellation,shading,core,interp,spp,shadow_map,triangles,seconds,seconds_min,seconds_max,"
      "rmse,psnr,max,p99,rmse_interior,psnr_interior,max_interior,p99_interior,rank,host\n";
  for (const SweepRun& run : r.runs)
    csv += fmt::format(
        "{},{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{:.9g},{:.4f},{:.9g},{:.9g},{:.9g},{:.4f},"
        "{:.9g},{:.9g},{},{}\n",
        run.c.tessellation, name_of(run.c.shading), name_of(run.c.core), name_of(run.c.interp),
        run.c.spp, run.c.shadow_map, run.triangles, run.seconds, run.seconds_min, run.seconds_max,
        run.all.rmse, run.all.psnr, run.all.max, run.all.p99, run.interior.rmse, run.interior.psnr,
        run.interior.max, run.interior.p99, run.rank, run.host);
  return csv;
}

std::string sweep_json(const SweepReport& r) {
  nlohmann::ordered_json j;
  j["scene"] = r.scene;
  j["width"] = r.width;
  j["height"] = r.height;
  j["threads"] = r.threads;
  j["repeat"] = r.repeat;
  j["ranks"] = ranks().size;
  j["reference"] = {{"spp", r.reference_spp},
                    {"seconds", r.reference_seconds},
                    {fmt::format("rmse_against_{}_spp", r.quarter_spp), r.convergence.rmse},
                    {fmt::format("max_against_{}_spp", r.quarter_spp), r.convergence.max_error}};
  j["orders"] = nlohmann::ordered_json::object();
  for (const auto& [mode, order] : r.orders) j["orders"][mode] = order;  // NaN/inf: null
  j["equal_time_winners"] = nlohmann::ordered_json::array();
  for (const auto& [budget, run] : r.winners)
    j["equal_time_winners"].push_back(
        {{"budget_seconds", budget}, {"run", run ? run_json(*run) : nlohmann::ordered_json()}});
  j["timing"] = {{"spread", r.noise.spread},
                 {"pareto_gap", std::isfinite(r.noise.gap) ? nlohmann::ordered_json(r.noise.gap)
                                                           : nlohmann::ordered_json()},
                 {"noisy", r.noise.noisy()}};
  j["pareto"] = nlohmann::ordered_json::array();
  for (const SweepRun* run : r.pareto) j["pareto"].push_back(run_json(*run));
  j["runs"] = nlohmann::ordered_json::array();
  for (const SweepRun& run : r.runs) j["runs"].push_back(run_json(run));
  return j.dump(2) + "\n";
}

}  // namespace shadelab::app
