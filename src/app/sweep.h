// sweep: speed against error — every combination of tessellation, shading mode, core, samples,
// interpolation and shadow-map size timed and measured against the reference core's image of
// the true surfaces — as `shadelab sweep` writes it and the Python module returns it.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "analysis/sweep.h"
#include "shadelab/compare.h"
#include "shadelab/image.h"
#include "shadelab/scene.h"

namespace shadelab::app {

struct SweepOptions {
  std::vector<int> tessellations = {4, 8, 16, 32, 64};  // at most kMaxSweepRuns combinations
  std::vector<std::string> shadings = {"flat", "gouraud", "phong"};
  std::vector<std::string> cores = {"raycast", "scanline"};
  std::vector<int> spps = {1, 4};
  std::vector<std::string> interps = {"perspective"};
  std::vector<int> shadow_maps;  // the scanline core's map sizes; empty: the scene's
  int reference_spp = 64;
  int repeat = 5;
  std::optional<int> width, height, threads;
  std::optional<int> frame;  // of an animated scene (default 0)
  bool progress = false;
  ProgressWatch watch;  // told the reference's and the runs' progress, if set (rank 0's)
};

// The most runs (combinations) a sweep may have.
inline constexpr std::size_t kMaxSweepRuns = 1000;

// Throws InputError for an option its flag would refuse (rules.h).
void check(const SweepOptions& options);

// A sweep checked and ready to run: the still it measures, at its final size, with the file's
// render options, and its combinations in order.
struct SweepPlan {
  SceneFile file;
  std::vector<ShadingMode> shadings;
  std::vector<SweepCombination> combos;
};

// The plan of a sweep of `file`: refused (InputError) for a model file or a morph (no true
// surface to measure against), for more than kMaxSweepRuns runs or more triangles than a shape
// may have, and (RunError, exit 3) for more memory than there is.
SweepPlan plan_sweep(const SceneFile& file, const SweepOptions& options);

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

struct SweepResult {
  SweepReport report;
  Image reference;  // the reference's image, at SweepOptions::reference_spp
};

// Renders the reference, then every run, and analyses them. Under mpirun the ranks share the
// reference's tiles and take the runs from a counter; rank 0's result holds every run, the
// others' none.
SweepResult run_sweep(const SweepPlan& plan, const SweepOptions& options);

// The runs as sweep.csv holds them (a header, a row a run), and the report as sweep.json.
std::string sweep_csv(const SweepReport& report);
std::string sweep_json(const SweepReport& report);

}  // namespace shadelab::app
