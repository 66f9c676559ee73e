// `shadelab sweep`: speed against error. Renders every combination of tessellation, shading,
// core, spp and interpolation, times each (median of --repeat frames, in the steady state: a
// warm-up frame, the core and framebuffer kept), and measures it against the reference core's
// image of the true surfaces: RMSE, PSNR, maximum and 99th-percentile error, over all pixels and
// over the interior (sweep.h). The analysis is the library's (sweep.h); this renders and writes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <omp.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <memory>

#include <fmt/format.h>

#include "analysis/sweep.h"
#include "base/input.h"
#include "base/stats.h"
#include "commands.h"
#include "cores/reference.h"
#include "frame/frame_renderer.h"
#include "image/output.h"
#include "kPlotSweepPy.h"
#include "ranks.h"
#include "rules.h"
#include "scene/animation.h"
#include "shadelab/compare.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "shadelab/shapes.h"

extern char** environ;

namespace shadelab::cli {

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
    return nlohmann::ordered_json{{"rmse", e.rmse}, {"psnr", e.psnr}, {"max", e.max}, {"p99", e.p99}};
  };
  return {{"tessellation", r.c.tessellation}, {"shading", name_of(r.c.shading)},
          {"core", name_of(r.c.core)},         {"interp", name_of(r.c.interp)},
          {"spp", r.c.spp},                    {"shadow_map", r.c.shadow_map},
          {"triangles", r.triangles},
          {"seconds", r.seconds},              {"seconds_min", r.seconds_min},
          {"seconds_max", r.seconds_max},      {"rmse", r.all.rmse},
          {"rmse_interior", r.interior.rmse},  {"all", err(r.all)},
          {"interior", err(r.interior)},       {"rank", r.rank},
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
                                bool show_progress) {
  const int w = ps.camera.width, h = ps.camera.height, spp = ps.spp;
  const Ranks& mpi = ranks();
  FrameShare share;
  share.part = mpi.rank, share.parts = mpi.size;
  FrameRenderer renderer(ps, FrameOptions(options).with_share(share), false);
  std::vector<std::uint32_t> seen(std::size_t(w) * h * spp, kMiss);  // another rank's: a miss
  Progress progress("reference", tile_count(w, h, renderer.tile_size()), show_progress);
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
    if (const std::optional<E> e = from_name<E>(n)) out.push_back(*e);  // CLI11 checked them
  return out;
}

// Renders every combination and measures it against the reference. Under mpirun each rank takes
// the next combination from a counter on rank 0, and rank 0 gets every run, in the
// combinations' order, each naming the rank and host that timed it (the others get none).
std::vector<SweepRun> measure_runs(const Scene& scene, const std::vector<SweepCombination>& combos,
                                   const ReferenceImage& reference, int repeat, bool quiet) {
  const Ranks& mpi = ranks();
  const std::size_t share = (combos.size() + std::size_t(mpi.size) - 1) / std::size_t(mpi.size);
  Progress progress("sweep", share * std::size_t(repeat), !quiet && mpi.root());
  std::vector<SweepRun> runs;
  std::vector<std::size_t> taken;
  int prepared_t = -1;
  ShadingMode prepared_mode = ShadingMode::Flat;
  PreparedScene ps;
  SharedCounter next_run;
  for (std::size_t i; (i = std::size_t(next_run.next())) < combos.size();) {
    const SweepCombination& c = combos[i];
    taken.push_back(i);
    if (c.tessellation != prepared_t || c.shading != prepared_mode) {
      Scene s = scene;
      for (Object& o : s.objects) retessellate(o, c.tessellation);
      s.render.shading = c.shading;
      ps = prepare(s);
      prepared_t = c.tessellation, prepared_mode = c.shading;
    }
    ps.spp = c.spp;
    if (c.shadow_map) ps.shadow_maps.size = c.shadow_map;
    std::vector<double> times;
    std::vector<std::uint32_t> prims(std::size_t(ps.camera.width) * ps.camera.height * c.spp);
    FrameRenderer renderer(
        ps, FrameOptions().with_core(c.core).with_interp(c.interp).with_threads(scene.render.threads),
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
    rows.insert(rows.end(), {double(taken[k]), double(mpi.rank), double(r.triangles), r.seconds,
                             r.all.rmse, r.all.psnr, r.all.max, r.all.p99, r.interior.rmse,
                             r.interior.psnr, r.interior.max, r.interior.p99, r.seconds_min,
                             r.seconds_max});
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

// What a sweep found, as it is written and printed.
struct SweepReport {
  std::string scene;
  int width, height, threads, repeat, reference_spp;
  double reference_seconds;
  int quarter_spp;
  Comparison convergence;  // the reference at quarter_spp against reference_spp
  std::vector<SweepRun> runs;
  // Filled by analyse():
  std::vector<const SweepRun*> pareto = {};
  std::vector<std::pair<std::string, double>> orders = {};  // per shading mode
  std::vector<std::pair<double, const SweepRun*>> winners = {};
  SweepNoise noise = {};  // the timing spread against the gaps the ranking depends on
};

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

std::string describe(const SweepRun& r) {
  return fmt::format("{} {} t={} {} spp{}{} ({:.1f} ms, RMSE {:.3g})", name_of(r.c.core),
                     name_of(r.c.shading), r.c.tessellation, r.c.spp,
                     r.c.interp == Interp::Screen ? " screen" : "",
                     r.c.shadow_map ? fmt::format(" map {}²", r.c.shadow_map) : "", 1e3 * r.seconds,
                     r.all.rmse);
}

// Runs a program with these arguments — no shell, so a path is never parsed as a command — its
// stdout to /dev/null and its stderr into `err`, and waits for it. Returns its exit status, or
// -1 when it could not be started (no such program) or did not exit by itself.
int run_program(const std::vector<std::string>& args, std::string& err) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) return -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDERR_FILENO);
  std::fflush(stdout);
  pid_t pid = 0;
  const int spawned = ::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_fds[1]);
  if (spawned == 0) {
    char buf[4096];
    for (ssize_t n; (n = ::read(pipe_fds[0], buf, sizeof buf)) != 0;) {
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) break;
      err.append(buf, std::size_t(n));
      if (err.size() > 65536) err.erase(0, err.size() - 65536);  // the end says why
    }
  }
  ::close(pipe_fds[0]);
  if (spawned != 0) return -1;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The last line of a program's stderr that says anything.
std::string last_line(const std::string& text) {
  const std::size_t end = text.find_last_not_of(" \t\r\n");
  if (end == std::string::npos) return "it exited with an error and said nothing";
  const std::size_t start = text.rfind('\n', end) + 1;  // npos + 1 == 0: the first line
  return text.substr(start, end + 1 - start);
}

// The plot script's exit status for "matplotlib is missing" (bench/plot_sweep.py).
constexpr int kNoMatplotlib = 5;

// sweep.csv, sweep.json, reference.png and the plots, committed together: the plots are drawn
// first, by the compiled-in script with Debian's matplotlib, into a staging folder beside them,
// so that a plot that cannot be written (a full disk) fails the sweep (RunError, exit 3) with
// nothing of it replaced. Without python3 or matplotlib the rest is written and the plots are
// not. Returns whether they were made.
bool write_sweep(const SweepReport& r, const Image& ref, const std::filesystem::path& dir) {
  std::string csv =
      "tessellation,shading,core,interp,spp,shadow_map,triangles,seconds,seconds_min,seconds_max,"
      "rmse,psnr,max,p99,rmse_interior,psnr_interior,max_interior,p99_interior,rank,host\n";
  for (const SweepRun& run : r.runs)
    csv += fmt::format(
        "{},{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{:.9g},{:.4f},{:.9g},{:.9g},{:.9g},{:.4f},"
        "{:.9g},{:.9g},{},{}\n",
        run.c.tessellation, name_of(run.c.shading), name_of(run.c.core), name_of(run.c.interp),
        run.c.spp, run.c.shadow_map, run.triangles, run.seconds, run.seconds_min, run.seconds_max, run.all.rmse,
        run.all.psnr, run.all.max,
        run.all.p99, run.interior.rmse, run.interior.psnr, run.interior.max, run.interior.p99,
        run.rank, run.host);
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
  const std::string json = j.dump(2) + "\n";

  const std::filesystem::path staging = dir / fmt::format(".sweep-plots.tmp.{}", ::getpid());
  std::error_code ec;
  std::filesystem::remove_all(staging, ec);
  if (!std::filesystem::create_directory(staging, ec) || ec)
    throw RunError(fmt::format("{}: cannot be made: {}", staging.string(), ec.message()));
  struct RemoveStaging {
    const std::filesystem::path& path;
    ~RemoveStaging() {
      std::error_code e;
      std::filesystem::remove_all(path, e);
    }
  } remove_staging{staging};
  write_file_atomically((staging / "sweep.json").string(), json);
  write_file_atomically((staging / "plot_sweep.py").string(), kPlotSweepPy);
  std::string said;
  const int status =
      run_program({"/usr/bin/python3", (staging / "plot_sweep.py").string(), staging.string()}, said);
  if (status != 0 && status != kNoMatplotlib && status != -1)
    throw RunError(fmt::format("sweep: the plots could not be made ({})", last_line(said)));

  std::vector<std::unique_ptr<OutputFile>> files;
  const auto file = [&](const char* name) {
    files.push_back(std::make_unique<OutputFile>((dir / name).string()));
    return files.back().get();
  };
  file("sweep.csv")->write(csv);
  file("sweep.json")->write(json);
  write_image(ref, *file("reference.png"));
  if (status == 0)
    for (const char* plot : {"error_vs_time.png", "convergence.png", "shadows.png"})
      if (std::filesystem::exists(staging / plot, ec))
        file(plot)->write(read_regular_file(staging / plot, (staging / plot).string(),
                                            std::uint64_t(1) << 30, "a plot"));
  std::vector<OutputFile*> all;
  for (auto& f : files) all.push_back(f.get());
  commit_together(all);
  return status == 0;
}

void print_sweep(const SweepReport& r, const std::string& output, bool plotted) {
  const bool has_maps = std::any_of(r.runs.begin(), r.runs.end(),
                                    [](const SweepRun& run) { return run.c.shadow_map > 0; });
  fmt::print(
      "sweep {}: {} runs at {}×{}, reference {} spp in {:.1f} s ({} → {} spp: RMSE {:.2g}, max "
      "{:.2g})\n",
      r.scene, r.runs.size(), r.width, r.height, r.reference_spp, r.reference_seconds,
      r.quarter_spp, r.reference_spp, r.convergence.rmse, r.convergence.max_error);
  for (const auto& [m, o] : r.orders) fmt::print("  order   {:8} {:.2f}\n", m, o);
  for (const auto& [budget, run] : r.winners)
    fmt::print("  ≤ {:3.0f} ms  {}\n", 1e3 * budget,
               run ? describe(*run) : std::string("nothing that fast"));
  fmt::print("  Pareto  {} runs; wrote {}/sweep.csv, sweep.json, reference.png{}\n",
             r.pareto.size(), output,
             plotted ? std::string(", error_vs_time.png, convergence.png") +
                           (has_maps ? ", shadows.png" : "")
                     : " (no plots: /usr/bin/python3 with matplotlib is missing)");
}

// Before anything is rendered: the runs' count within kMaxSweepRuns, each tessellation's
// shapes within the scene's triangle limit, and the larger of the reference's frame and the
// largest run's (with the reference's image kept beside it) within the memory available (exit 3
// with the breakdown, as render's).
void check_sweep(const Scene& scene, const std::vector<SweepCombination>& combos,
                 const SweepArgs& args) {
  if (combos.size() > kMaxSweepRuns)
    throw InputError(fmt::format("the sweep's lists make {} runs (tessellations × shadings × "
                                 "cores × spp × interpolations × shadow maps), more than the {} "
                                 "a sweep may have",
                                 combos.size(), kMaxSweepRuns));
  check_reference_scene(scene);
  const std::uint64_t pixels = std::uint64_t(scene.image.width) * scene.image.height;
  // The reference's image, its object a pixel, and (while it renders) each sample's object.
  const std::uint64_t kept = pixels * (12 + 4);
  Scene settings = scene;  // the image and render settings alone: the sizes come from `size`
  settings.objects.clear();
  FrameMemory largest = estimate_frame_memory(scene, Core::Reference);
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
          throw InputError(fmt::format("--tessellation {}: {} would have {:.3g} triangles, more "
                                       "than the {:.3g} a shape may have",
                                       c.tessellation, o.label, n,
                                       limits.max_generated_triangles));
        size.triangles += std::uint64_t(n);
        size.vertices +=
            redone ? std::uint64_t(n) : o.mesh.positions.size() + o.mesh.normals.size();
      }
      sized_t = c.tessellation;
    }
    settings.render.spp = c.spp;
    if (c.shadow_map) settings.render.shadow_map = c.shadow_map;
    FrameMemory m = estimate_frame_memory(settings, size, c.core, true);
    m.image += kept;
    if (m.total() > largest.total()) largest = m;
  }
  check_frame_memory(largest);
}

// The scanline core's map sizes: --shadow-map's, or the scene's own when its lights cast
// shadows; none for a scene whose lights cast none (which refuses --shadow-map).
std::vector<int> shadow_map_sizes(const Scene& scene, const SweepArgs& args) {
  const bool casting = scene.casts_shadows();
  if (!args.shadow_maps.empty() && !casting)
    throw InputError(fmt::format("{}: --shadow-map: no light of the scene casts shadows (a light "
                                 "with shadows = true)",
                                 scene.name));
  if (!args.shadow_maps.empty()) return args.shadow_maps;
  return casting ? std::vector<int>{scene.render.shadow_map} : std::vector<int>{};
}

}  // namespace

namespace {

// Every argument checked as its flag is (rules.h): the Python module builds SweepArgs itself.
void check(const SweepArgs& args) {
  const auto each = [](const char* flag, const auto& list, auto rule) {
    if (list.empty()) throw InputError(fmt::format("{}: an empty list", flag));
    for (const auto& v : list) require(flag, rule(v), v);
  };
  each("--tessellation", args.tessellations,
       [](long long t) { return range_problem(t, kTessellationRange); });
  each("--shading", args.shadings,
       [](const std::string& v) { return choice_problem(v, names_of<ShadingMode>()); });
  each("--core", args.cores, [](const std::string& v) {
    return choice_problem(v, {name_of(Core::Raycast), name_of(Core::Scanline)});
  });
  each("--spp", args.spps, spp_rule);
  each("--interp", args.interps,
       [](const std::string& v) { return choice_problem(v, names_of<Interp>()); });
  for (int m : args.shadow_maps) require("--shadow-map", range_problem(m, kShadowMapRange), m);
  require("--reference-spp", spp_rule(args.reference_spp), args.reference_spp);
  require("--repeat", range_problem(args.repeat, kSweepRepeatRange), args.repeat);
  for (const auto& [flag, v] : {std::pair{"--width", args.width}, {"--height", args.height}})
    if (v) require(flag, range_problem(*v, kImageSideRange), *v);
  if (args.threads) require("--threads", range_problem(*args.threads, kThreadsRange), *args.threads);
}

}  // namespace

int run_sweep(const SweepArgs& args) {
  check(args);
  // The output directory first: a path that cannot take the results is exit 2 before any work.
  // As render's -o: the folder it goes in must exist (the directory itself is made).
  std::error_code ec;
  std::filesystem::path dir(args.output);
  if (!dir.has_filename()) dir = dir.parent_path();  // "sweep/"
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw InputError(fmt::format("-o {}: is not a directory", args.output));
  const std::filesystem::path parent = dir.has_parent_path() ? dir.parent_path() : ".";
  if (!std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(parent, ec))
    throw InputError(
        fmt::format("-o {}: directory '{}' does not exist", args.output, parent.string()));
  std::filesystem::create_directory(dir, ec);
  if (ec)
    throw InputError(
        fmt::format("-o {}: cannot create the directory: {}", args.output, ec.message()));
  check_output_file((dir / "sweep.csv").string(), "-o");

  const std::string& name = args.loaded ? args.loaded->name : args.scene;
  if (is_model_file(name) && (!args.loaded || args.loaded->light_rig))
    throw InputError(fmt::format("{}: a sweep measures tessellations against true surfaces, and "
                                 "a model file has none (sweep a scene of shapes)",
                                 name));
  if (args.threads && *args.threads > 0) omp_set_num_threads(*args.threads);  // the whole run
  Scene scene = args.loaded ? *args.loaded : load_scene(args.scene);
  if (!args.loaded && !args.quiet) print_warnings(scene);
  for (const Object& o : scene.objects)
    if (!o.morph_to.empty())
      throw InputError(fmt::format("{}: {} morphs: a blend has no true surface to sweep against",
                                   name, o.label));
  scene = still_of(scene, args.frame);
  if (args.width) scene.image.width = *args.width;
  if (args.height) scene.image.height = *args.height;
  if (args.width || args.height) frame_scene(scene);  // a fitted camera, at the final size
  if (args.threads) scene.render.threads = *args.threads;

  const std::vector<ShadingMode> shadings = values_named<ShadingMode>(args.shadings);
  const std::vector<SweepCombination> combos = sweep_combinations(
      args.tessellations, shadings, values_named<Core>(args.cores),
      values_named<Interp>(args.interps), args.spps, shadow_map_sizes(scene, args));
  check_sweep(scene, combos, args);
  if (!args.quiet && ranks().root())
    fmt::print("sweep {}: {} run{} of {} frame{} each, after the reference\n", scene.name,
               combos.size(), combos.size() == 1 ? "" : "s", args.repeat,
               args.repeat == 1 ? "" : "s");

  // Every rank has read its scene and checked the sweep: all go on to share it, or all stop.
  agree({scene.image.width, scene.image.height, args.reference_spp,
         static_cast<long long>(combos.size()), "runs"},
        true);

  // The reference, at --reference-spp, and at a quarter of it to show that it has converged.
  scene.render.shading = ShadingMode::Flat;
  PreparedScene ref_ps = prepare(scene);
  const int threads = scene.render.threads;
  const FrameOptions ref_options =
      FrameOptions().with_core(Core::Reference).with_threads(threads).with_prims(true).with_scene(&scene);
  ref_ps.spp = args.reference_spp;
  const ReferenceImage reference = render_reference(ref_ps, ref_options, !args.quiet && ranks().root());
  const Image& ref = reference.image;
  const double ref_seconds = reference.seconds;
  const int quarter_spp = std::max(1, args.reference_spp / 4);
  ref_ps.spp = quarter_spp;
  const Image ref_quarter = render_reference(ref_ps, ref_options, false).image;
  const Comparison convergence = compare_images(ref_quarter, ref, 1.0 / 255.0);

  const std::vector<SweepRun> runs = measure_runs(scene, combos, reference, args.repeat, args.quiet);
  if (!ranks().root()) return kExitOk;  // rank 0 writes the one report

  SweepReport report{scene.name, ref_ps.camera.width, ref_ps.camera.height,
                     resolve_threads(threads), args.repeat, args.reference_spp, ref_seconds,
                     quarter_spp, convergence, runs};
  const int top_spp = *std::max_element(args.spps.begin(), args.spps.end());
  analyse(report, shadings, top_spp);
  report.noise = sweep_noise(report.runs);
  if (report.noise.noisy() && !args.quiet)
    fmt::print(stderr,
               "shadelab: warning: a run's frame times spread by {:.0f} % of its median, more "
               "than the {:.0f} % between the closest runs of the Pareto front: the ranking and "
               "the equal-time winners may be noise (a quieter machine or a larger --repeat)\n",
               100 * report.noise.spread, 100 * report.noise.gap);
  const bool plotted = write_sweep(report, ref, dir);
  if (!args.quiet) print_sweep(report, args.output, plotted);
  return kExitOk;
}

}  // namespace shadelab::cli
