// `shadelab sweep`: speed against error. Renders every combination of tessellation, shading,
// core, spp and interpolation, times each (median of --repeat frames), and measures it against
// the reference core's image of the true surfaces: RMSE, PSNR, maximum and 99th-percentile
// error, over all pixels and over the interior (pixels whose every sample sees one object, the
// same in both images). Frames are
// timed in the steady state (FrameRenderer: a warm-up frame, the core and framebuffer kept).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "commands.h"
#include "kPlotSweepPy.h"
#include "shadelab/names.h"
#include "shadelab/compare.h"
#include "shadelab/error.h"
#include "shadelab/film.h"
#include "shadelab/image.h"
#include "shadelab/output.h"
#include "shadelab/prepare.h"
#include "shadelab/reference.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "shadelab/stats.h"

namespace shadelab::cli {

namespace {

struct Errors {
  double rmse = 0, psnr = 0, max = 0, p99 = 0;
};

// Errors against the reference over the pixels `mask` selects (all when null). Identical
// images' PSNR is written as 999 dB, so that the CSV stays numeric.
Errors errors_of(const Image& image, const Image& reference,
                 const std::vector<std::uint8_t>* mask) {
  const Comparison c = compare_images(image, reference, 1.0 / 255.0, {}, {}, mask);
  return {c.rmse, std::isfinite(c.psnr) ? c.psnr : 999.0, c.max_error, c.p99};
}

struct Run {
  int tessellation;
  std::string shading, core, interp;
  int spp;
  std::size_t triangles;
  double seconds;  // median frame
  Errors all, interior;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// −slope of log(error) against log(t).
double convergence_order(const std::vector<std::pair<double, double>>& pts) {
  std::vector<std::pair<double, double>> l;
  for (auto [t, e] : pts)
    if (e > 0) l.emplace_back(std::log(t), std::log(e));
  if (l.size() < 2) return NAN;
  double mx = 0, my = 0;
  for (auto [x, y] : l) mx += x, my += y;
  mx /= double(l.size()), my /= double(l.size());
  double sxy = 0, sxx = 0;
  for (auto [x, y] : l) sxy += (x - mx) * (y - my), sxx += (x - mx) * (x - mx);
  return sxx > 0 ? -sxy / sxx : NAN;
}

std::string run_json(const Run& r) {
  const auto err = [](const Errors& e) {
    return fmt::format("{{\"rmse\": {:.9g}, \"psnr\": {:.4f}, \"max\": {:.9g}, \"p99\": {:.9g}}}",
                       e.rmse, e.psnr, e.max, e.p99);
  };
  return fmt::format(
      "{{\"tessellation\": {}, \"shading\": \"{}\", \"core\": \"{}\", \"interp\": \"{}\", \"spp\": "
      "{}, "
      "\"triangles\": {}, \"seconds\": {:.6f}, \"rmse\": {:.9g}, \"rmse_interior\": {:.9g}, "
      "\"all\": {}, "
      "\"interior\": {}}}",
      r.tessellation, r.shading, r.core, r.interp, r.spp, r.triangles, r.seconds, r.all.rmse,
      r.interior.rmse, err(r.all), err(r.interior));
}

// The reference's image of the true surfaces, and for each pixel the object all its samples hit
// (−1: a miss, or several objects).
struct ReferenceImage {
  Image image;
  std::vector<int> objects;
  double seconds = 0;
};

ReferenceImage render_reference(const PreparedScene& ps, const FrameOptions& options,
                                bool show_progress) {
  const int w = ps.camera.width, h = ps.camera.height, spp = ps.spp;
  FrameRenderer renderer(ps, options, false);
  std::vector<std::uint32_t> seen(std::size_t(w) * h * spp);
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
  return r;
}

}  // namespace

int run_sweep(const SweepArgs& args) {
  // The output directory first: a path that cannot take the results is exit 2 before any work.
  std::error_code ec;
  const std::filesystem::path dir(args.output);
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw InputError(fmt::format("-o {}: is not a directory", args.output));
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw InputError(
        fmt::format("-o {}: cannot create the directory: {}", args.output, ec.message()));
  check_output_file((dir / "sweep.csv").string(), "-o");

  Scene scene = load_scene(args.scene);
  if (args.width) scene.image.width = *args.width;
  if (args.height) scene.image.height = *args.height;
  if (args.threads) scene.render.threads = *args.threads;

  // The reference, at --reference-spp, and at a quarter of it to show that it has converged.
  scene.render.shading = ShadingMode::Flat;
  PreparedScene ref_ps = prepare(scene);
  const int threads = scene.render.threads;
  const FrameOptions ref_options{Core::Reference, Interp::Perspective, threads, false, true, &scene};
  ref_ps.spp = args.reference_spp;
  const ReferenceImage reference = render_reference(ref_ps, ref_options, !args.quiet);
  const Image& ref = reference.image;
  const std::vector<int>& ref_objects = reference.objects;
  const double ref_seconds = reference.seconds;
  const int quarter_spp = std::max(1, args.reference_spp / 4);
  ref_ps.spp = quarter_spp;
  const Image ref_quarter = render_reference(ref_ps, ref_options, false).image;
  const Comparison convergence = compare_images(ref_quarter, ref, 1.0 / 255.0);

  struct Combo {
    int t;
    ShadingMode mode;
    Core core;
    Interp interp;
    int spp;
  };
  std::vector<Combo> combos;
  for (int t : args.tessellations)
    for (const std::string& m : args.shadings)
      for (const std::string& c : args.cores)
        for (const std::string& i : args.interps)
          for (int spp : args.spps) {
            const Core core = c == "raycast" ? Core::Raycast : Core::Scanline;
            const Interp interp = i == "screen" ? Interp::Screen : Interp::Perspective;
            if (core == Core::Raycast && interp == Interp::Screen)
              continue;  // only the scanline core interpolates
            combos.push_back({t,
                              m == "flat"      ? ShadingMode::Flat
                              : m == "gouraud" ? ShadingMode::Gouraud
                                               : ShadingMode::Phong,
                              core, interp, spp});
          }
  Progress progress("sweep", combos.size() * std::size_t(args.repeat), !args.quiet);
  std::vector<Run> runs;
  int prepared_t = -1;
  ShadingMode prepared_mode = ShadingMode::Flat;
  PreparedScene ps;
  for (const Combo& c : combos) {
    if (c.t != prepared_t || c.mode != prepared_mode) {
      Scene s = scene;
      for (Object& o : s.objects) retessellate(o, c.t);
      s.render.shading = c.mode;
      ps = prepare(s);
      prepared_t = c.t, prepared_mode = c.mode;
    }
    ps.spp = c.spp;
    std::vector<double> times;
    std::vector<std::uint32_t> prims(std::size_t(ps.camera.width) * ps.camera.height * c.spp);
    FrameRenderer renderer(ps, FrameOptions{c.core, c.interp, threads}, true);
    for (int r = 0; r < args.repeat; ++r) {
      times.push_back(renderer.render(r + 1 == args.repeat ? prims.data() : nullptr));
      progress.tick();
    }
    const Image& image = renderer.image();
    // Interior: every sample of the pixel sees the same object, in this image and in the
    // reference — so that shading error is told apart from silhouette error.
    const auto object_of = [&](std::uint32_t prim) {
      if (prim == Hit::kMiss) return -1;
      return int(std::upper_bound(ps.object_first.begin(), ps.object_first.end(), prim) -
                 ps.object_first.begin()) -
             1;
    };
    std::vector<std::uint8_t> interior(ref_objects.size(), 0);
    for (std::size_t p = 0; p < interior.size(); ++p) {
      bool same = ref_objects[p] >= 0;
      for (int s = 0; s < c.spp && same; ++s)
        same = object_of(prims[p * c.spp + s]) == ref_objects[p];
      interior[p] = same;
    }
    runs.push_back({c.t, name_of(c.mode), name_of(c.core), name_of(c.interp), c.spp,
                    ps.triangle_count(), median(times), errors_of(image, ref, nullptr),
                    errors_of(image, ref, &interior)});
  }
  progress.done();

  // The Pareto front: no other run is both faster and more accurate.
  std::vector<const Run*> pareto;
  for (const Run& r : runs) {
    bool dominated = false;
    for (const Run& o : runs)
      dominated = dominated || (o.seconds <= r.seconds && o.all.rmse < r.all.rmse) ||
                  (o.seconds < r.seconds && o.all.rmse <= r.all.rmse);
    if (!dominated) pareto.push_back(&r);
  }
  // The fitted convergence order of each mode: the ray-cast core at the most samples.
  const int top_spp = *std::max_element(args.spps.begin(), args.spps.end());
  std::vector<std::pair<std::string, double>> orders;
  for (const std::string& m : args.shadings) {
    std::vector<std::pair<double, double>> pts;
    for (const Run& r : runs)
      if (r.core == "raycast" && r.shading == m && r.spp == top_spp)
        pts.emplace_back(r.tessellation, r.interior.rmse);
    orders.emplace_back(m, convergence_order(pts));
  }
  // Equal-time winners: the least error within each budget.
  std::vector<std::pair<double, const Run*>> winners;
  for (double budget : {0.010, 0.030, 0.100}) {
    const Run* best = nullptr;
    for (const Run& r : runs)
      if (r.seconds <= budget && (!best || r.all.rmse < best->all.rmse)) best = &r;
    winners.emplace_back(budget, best);
  }

  const auto describe = [](const Run& r) {
    return fmt::format("{} {} t={} {} spp{} ({:.1f} ms, RMSE {:.3g})", r.core, r.shading,
                       r.tessellation, r.spp, r.interp == "screen" ? " screen" : "",
                       1e3 * r.seconds, r.all.rmse);
  };
  std::string csv =
      "tessellation,shading,core,interp,spp,triangles,seconds,rmse,psnr,max,p99,rmse_interior,psnr_"
      "interior,"
      "max_interior,p99_interior\n";
  for (const Run& r : runs)
    csv += fmt::format(
        "{},{},{},{},{},{},{:.6f},{:.9g},{:.4f},{:.9g},{:.9g},{:.9g},{:.4f},{:.9g},{:.9g}\n",
        r.tessellation, r.shading, r.core, r.interp, r.spp, r.triangles, r.seconds, r.all.rmse,
        r.all.psnr, r.all.max, r.all.p99, r.interior.rmse, r.interior.psnr, r.interior.max,
        r.interior.p99);
  std::string json = fmt::format(
      "{{\n  \"scene\": {},\n  \"width\": {},\n  \"height\": {},\n  \"threads\": {},\n  "
      "\"repeat\": {},\n"
      "  \"reference\": {{\"spp\": {}, \"seconds\": {:.3f}, \"rmse_against_{}_spp\": {:.9g}, "
      "\"max_against_{}_spp\": {:.9g}}},\n",
      json_string(scene.name), ref_ps.camera.width, ref_ps.camera.height, resolve_threads(threads),
      args.repeat, args.reference_spp, ref_seconds, quarter_spp, convergence.rmse, quarter_spp,
      convergence.max_error);
  json += "  \"orders\": {";
  for (std::size_t i = 0; i < orders.size(); ++i)
    json += fmt::format(
        "{}\"{}\": {}", i ? ", " : "", orders[i].first,
        std::isfinite(orders[i].second) ? fmt::format("{:.4f}", orders[i].second) : "null");
  json += "},\n  \"equal_time_winners\": [";
  for (std::size_t i = 0; i < winners.size(); ++i)
    json +=
        fmt::format("{}{{\"budget_seconds\": {}, \"run\": {}}}", i ? ", " : "", winners[i].first,
                    winners[i].second ? run_json(*winners[i].second) : "null");
  json += "],\n  \"pareto\": [\n";
  for (std::size_t i = 0; i < pareto.size(); ++i)
    json += "    " + run_json(*pareto[i]) + (i + 1 < pareto.size() ? ",\n" : "\n");
  json += "  ],\n  \"runs\": [\n";
  for (std::size_t i = 0; i < runs.size(); ++i)
    json += "    " + run_json(runs[i]) + (i + 1 < runs.size() ? ",\n" : "\n");
  json += "  ]\n}\n";
  const std::string ref_path = (dir / "reference.png").string();
  OutputFile csv_file((dir / "sweep.csv").string()), json_file((dir / "sweep.json").string()),
      ref_file(ref_path);
  csv_file.write(csv);
  json_file.write(json);
  write_image(ref, ref_file);
  commit_together({&csv_file, &json_file, &ref_file});

  // The plots, by the compiled-in script with Debian's matplotlib.
  const std::filesystem::path script = dir / ".plot_sweep.py";
  write_file_atomically(script.string(), kPlotSweepPy);
  const int status = std::system(
      fmt::format("/usr/bin/python3 '{}' '{}' 2>&1", script.string(), dir.string()).c_str());
  std::filesystem::remove(script, ec);
  const bool plotted = status == 0;

  if (!args.quiet) {
    fmt::print(
        "sweep {}: {} runs at {}×{}, reference {} spp in {:.1f} s ({} → {} spp: RMSE {:.2g}, max "
        "{:.2g})\n",
        scene.name, runs.size(), ref_ps.camera.width, ref_ps.camera.height, args.reference_spp,
        ref_seconds, quarter_spp, args.reference_spp, convergence.rmse, convergence.max_error);
    for (const auto& [m, o] : orders) fmt::print("  order   {:8} {:.2f}\n", m, o);
    for (const auto& [b, r] : winners)
      fmt::print("  ≤ {:3.0f} ms  {}\n", 1e3 * b,
                 r ? describe(*r) : std::string("nothing that fast"));
    fmt::print("  Pareto  {} runs; wrote {}/sweep.csv, sweep.json, reference.png{}\n",
               pareto.size(), args.output,
               plotted ? ", error_vs_time.png, convergence.png"
                       : " (no plots: /usr/bin/python3 with matplotlib is missing)");
  }
  return kExitOk;
}

}  // namespace shadelab::cli
