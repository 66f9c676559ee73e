#include "app/compare.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/overrides.h"
#include "app/rules.h"
#include "app/still.h"
#include "base/stopwatch.h"
#include "base/words.h"
#include "cores/registry.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"

namespace shadelab::app {

void check(const CompareOptions& o) {
  for (const auto& [flag, core] : {std::pair{"--a", &o.a}, {"--b", &o.b}})
    require_choice(flag, *core, names_of<Core>());
  require("--fail", fail_problem(o.fail), o.fail);
  require("--failpercent", fail_percent_problem(o.fail_percent), o.fail_percent);
  if (o.diff_scale) require("--diff-scale", diff_scale_problem(*o.diff_scale), *o.diff_scale);
  require("--repeat", range_problem(o.repeat, kRepeatRange), o.repeat);
}

namespace {

// --diff-scale's text read once: the refusal (empty when it is good) and, when it is, what it
// sets.
std::string read_diff_scale(const std::string& text, bool& log, std::optional<double>& white) {
  log = text.rfind("log", 0) == 0;
  white.reset();
  if (log && text.size() == 3) return "";
  if (log && text[3] != ':') return fmt::format("E, log or log:E, not '{}'", text);
  const double v = parse_number(log ? text.substr(4) : text);
  if (std::isnan(v) && !log)
    return fmt::format("the error shown white (a number), log or log:E, not '{}'{}", text,
                       suggestion(text, {"log"}));
  const std::string why = diff_scale_problem(v);
  if (!why.empty()) return fmt::format("{}, not '{}'", why, text);
  white = v;
  return "";
}

}  // namespace

std::string diff_scale_refusal(const std::string& text) {
  bool log = false;
  std::optional<double> white;
  return read_diff_scale(text, log, white);
}

std::string set_diff_scale(const std::string& text, CompareOptions& options) {
  std::optional<double> white;
  std::string why = read_diff_scale(text, options.diff_log, white);
  if (why.empty()) options.diff_scale = white;
  return why;
}

CompareResult compare(const SceneFile& file, const CompareOptions& o, double load_seconds) {
  const Scene& scene = file.scene;
  check(o);
  const Core core_a = pick<Core>(o.a), core_b = pick<Core>(o.b);
  for (Core c : {core_a, core_b}) check_core(scene, c);
  // Both cores' frames are kept: the larger core's estimate, with two framebuffers.
  const FrameMemory ma = estimate_frame_memory(scene, file.render, core_a, true, 2),
                    mb = estimate_frame_memory(scene, file.render, core_b, true, 2);
  check_frame_memory(ma.total() >= mb.total() ? ma : mb);

  const Stopwatch sw;
  const PreparedScene ps = prepare(file);
  const double prepare_seconds = sw.seconds();

  const auto options = [&](Core core) {
    return frame_options(file, core)
        .with_progress(o.progress)
        .with_watch(o.watch)
        .with_prims(true)
        .with_shadows(true)
        .with_repeat(o.repeat);
  };
  const Frame a = render_frame(ps, options(core_a));
  const Frame b = render_frame(ps, options(core_b));
  CompareResult r;
  r.scene = scene.name;
  r.shading = name_of(file.render.shading);
  r.width = ps.camera.width, r.height = ps.camera.height, r.spp = ps.spp;
  r.triangles = ps.triangle_count();
  r.shadow_lights = ps.lighting.shadow_lights;
  r.figures = compare_images(a.image, b.image, o.fail, a.prims, b.prims);
  r.shadows = compare_shadows(a.shadows, b.shadows, r.shadow_lights);
  // A pixel that is not a number is never an agreement, whatever --failpercent allows.
  r.pass = r.figures.non_finite == 0 && r.figures.over_fraction * 100.0 <= o.fail_percent;
  r.scale.log = o.diff_log;
  r.scale.full = o.diff_scale ? *o.diff_scale : std::max(r.figures.max_error, o.fail);
  if (o.heat_map) {
    r.heat_map = error_heat_map(a.image, b.image, r.scale);
    r.heat_bar = heat_map_bar(heat_bar_layout(r.width, r.height, r.scale), r.scale);
  }
  // A core that sees surfaces, not triangles (the reference): no visibility to compare.
  r.has_visibility = !a.prims.empty() && !b.prims.empty();
  r.a = frame_stats(file, ps, core_a, a);
  r.b = frame_stats(file, ps, core_b, b);
  for (RenderStats* st : {&r.a, &r.b}) {
    Timings& t = st->seconds;
    t.load = load_seconds;
    t.prepare = prepare_seconds;
    t.total = t.load + t.prepare + t.build + t.setup + t.render;
  }
  return r;
}

std::string compare_json(const CompareResult& r, double fail) {
  const Comparison& c = r.figures;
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
      r.has_visibility ? nlohmann::ordered_json(c.visibility_agreement) : nlohmann::ordered_json();
  j["threshold"] = fail;
  j["pass"] = r.pass;
  j["a"] = stats_json(r.a);
  j["b"] = stats_json(r.b);
  j["shadow_disagreement"] =
      r.shadow_lights > 0 ? nlohmann::ordered_json(r.shadows.fraction()) : nlohmann::ordered_json();
  return j.dump(2) + "\n";
}

}  // namespace shadelab::app
