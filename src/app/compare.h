// compare: a scene rendered by two cores and the images held against each other — the figures,
// the verdict, each core's stats and the heat map — as `shadelab compare` reports them and the
// Python module returns them.
#pragma once

#include <optional>
#include <string>

#include "base/stats.h"
#include "shadelab/compare.h"
#include "shadelab/image.h"
#include "shadelab/scene.h"

namespace shadelab::app {

struct CompareOptions {
  std::string a = "raycast", b = "scanline";
  double fail = 1.0 / 255.0;   // a pixel whose error exceeds this is "off"
  double fail_percent = 0.01;  // the comparison fails when more than this % of pixels are off
  // The error the heat map shows as white; default the larger of the largest error and `fail`.
  std::optional<double> diff_scale;
  bool diff_log = false;  // the heat map's scale logarithmic (HeatScale)
  int repeat = 1;  // frames per core, as render's --repeat: the median of frames 2…N is timed
  bool progress = false;
  ProgressWatch watch;  // told each core's frames' progress, if set
  bool heat_map = false;  // make CompareResult::heat_map
};

// Throws InputError for an option its flag would refuse (rules.h).
void check(const CompareOptions& options);

// --diff-scale's value: E (linear, white at E), "log" (logarithmic, white at the default) or
// "log:E". Why `text` is refused, or "" …
std::string diff_scale_refusal(const std::string& text);
// … and what it sets in `options` (nothing when it refuses the text: its refusal is returned).
std::string set_diff_scale(const std::string& text, CompareOptions& options);

struct CompareResult {
  std::string scene, shading;
  int width = 0, height = 0, spp = 1;
  std::size_t triangles = 0;
  int shadow_lights = 0;
  Comparison figures;
  ShadowComparison shadows;
  bool has_visibility = false;  // both cores see triangles (not the reference's surfaces)
  bool pass = false;
  HeatScale scale;        // the heat map's: `full` the error it shows as white
  RenderStats a, b;       // each core's frame, load and prepare included (set by the caller)
  Image heat_map;         // with CompareOptions::heat_map: the images' size
  Image heat_bar;         // … and its colour bar (heat_map_bar), to go under it
};

// Both cores' frames of `file` (read, its overrides applied) and the comparison: one prepared
// scene under the file's render options, each core's frame. `load_seconds` goes into both
// cores' stats.
CompareResult compare(const SceneFile& file, const CompareOptions& options, double load_seconds);

// compare's --stats: the figures, the threshold and the verdict, and both cores' render stats.
// Identical images have an infinite PSNR, which JSON writes as null (nlohmann-json does).
std::string compare_json(const CompareResult& r, double fail);

}  // namespace shadelab::app
