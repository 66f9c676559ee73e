// The analysis behind `shadelab sweep` (speed against error): which runs to make, which pixels
// count as interior, and what the runs show — the Pareto front, the fitted convergence order,
// the equal-time winners. The command (src/cli/sweep.cpp) renders and writes; this decides.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "shadelab/scene.h"
#include "shading/shading.h"

namespace shadelab {

struct SweepCombination {
  int tessellation;
  ShadingMode shading;
  Core core;
  Interp interp;
  int spp;
  int shadow_map = 0;  // the scanline core's map size (texels a side); 0: no maps
};

// Every combination, tessellation outermost (so that each tessellation and mode is prepared
// once), leaving out the ray-cast core with screen-space interpolation (only the scanline core
// interpolates). With `shadow_maps` (a scene whose lights cast shadows), the scanline core's
// runs are made at each map size; the ray-cast core traces rays and has one run.
std::vector<SweepCombination> sweep_combinations(const std::vector<int>& tessellations,
                                                 const std::vector<ShadingMode>& shadings,
                                                 const std::vector<Core>& cores,
                                                 const std::vector<Interp>& interps,
                                                 const std::vector<int>& spps,
                                                 const std::vector<int>& shadow_maps = {});

struct SweepErrors {
  double rmse = 0, psnr = 0, max = 0, p99 = 0;  // against the reference
};

struct SweepRun {
  SweepCombination c{};
  std::size_t triangles = 0;
  double seconds = 0;  // the median frame
  double seconds_min = 0, seconds_max = 0;  // the spread of the timed frames
  SweepErrors all, interior;
  int rank = 0;      // the process that timed it (under mpirun; else 0)
  std::string host;  // and the machine it ran on
};

// The pixels where shading error is told apart from silhouette error: every one of the pixel's
// `spp` samples (prims, image_sample_index order) sees the object the reference saw there
// (reference_objects[p] ≥ 0). object_first: each object's first triangle, and one past the last.
std::vector<std::uint8_t> interior_mask(const std::vector<int>& reference_objects,
                                        const std::vector<std::uint32_t>& prims, int spp,
                                        const std::vector<std::uint32_t>& object_first);

// The runs no other run beats on both time and RMSE (over all pixels), in the order given.
std::vector<const SweepRun*> pareto_front(const std::vector<SweepRun>& runs);

// The fitted order p of error ≈ C·t^−p: −slope of log(error) against log(t), least squares over
// the points with error > 0; NaN with fewer than two.
double convergence_order(const std::vector<std::pair<double, double>>& points);

// Whether the runs' timing spread can decide the ranking: the widest relative spread
// ((max − min) / median) of any run, against the smallest relative gap between the frame times
// of consecutive runs of the Pareto front, which the equal-time winners and the front depend
// on. Returns the spread and the gap; noisy when spread > gap.
struct SweepNoise {
  double spread = 0, gap = HUGE_VAL;
  bool noisy() const { return spread > gap; }
};
SweepNoise sweep_noise(const std::vector<SweepRun>& runs);

// For each budget (seconds), the run of least RMSE that fits in it, or nullptr.
std::vector<std::pair<double, const SweepRun*>> equal_time_winners(
    const std::vector<SweepRun>& runs, const std::vector<double>& budgets);

}  // namespace shadelab
