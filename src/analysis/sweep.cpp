#include "analysis/sweep.h"

#include <algorithm>
#include <cmath>

#include "cores/registry.h"

namespace shadelab {

std::vector<SweepCombination> sweep_combinations(const std::vector<int>& tessellations,
                                                 const std::vector<ShadingMode>& shadings,
                                                 const std::vector<Core>& cores,
                                                 const std::vector<Interp>& interps,
                                                 const std::vector<int>& spps,
                                                 const std::vector<int>& shadow_maps) {
  std::vector<SweepCombination> out;
  const std::vector<int> no_maps = {0};
  for (int t : tessellations)
    for (ShadingMode m : shadings)
      for (Core c : cores)
        for (Interp i : interps)
          for (int spp : spps)
            for (int map : core_row(c).shadow_maps && !shadow_maps.empty() ? shadow_maps : no_maps)
              if (i != Interp::Screen || core_row(c).screen_interp)
                out.push_back({t, m, c, i, spp, map});
  return out;
}

std::vector<std::uint8_t> interior_mask(const std::vector<int>& reference_objects,
                                        const std::vector<std::uint32_t>& prims, int spp,
                                        const std::vector<std::uint32_t>& object_first) {
  const auto object_of = [&](std::uint32_t prim) {
    if (prim == kMiss) return -1;
    return int(std::upper_bound(object_first.begin(), object_first.end(), prim) -
               object_first.begin()) -
           1;
  };
  std::vector<std::uint8_t> interior(reference_objects.size(), 0);
  for (std::size_t p = 0; p < interior.size(); ++p) {
    bool same = reference_objects[p] >= 0;
    for (int s = 0; s < spp && same; ++s)
      same = object_of(prims[p * std::size_t(spp) + std::size_t(s)]) == reference_objects[p];
    interior[p] = same;
  }
  return interior;
}

std::vector<const SweepRun*> pareto_front(const std::vector<SweepRun>& runs) {
  std::vector<const SweepRun*> front;
  for (const SweepRun& r : runs) {
    bool dominated = false;
    for (const SweepRun& o : runs)
      dominated = dominated || (o.seconds <= r.seconds && o.all.rmse < r.all.rmse) ||
                  (o.seconds < r.seconds && o.all.rmse <= r.all.rmse);
    if (!dominated) front.push_back(&r);
  }
  return front;
}

double convergence_order(const std::vector<std::pair<double, double>>& points) {
  std::vector<std::pair<double, double>> l;
  for (auto [t, e] : points)
    if (e > 0) l.emplace_back(std::log(t), std::log(e));
  if (l.size() < 2) return NAN;
  double mx = 0, my = 0;
  for (auto [x, y] : l) mx += x, my += y;
  mx /= double(l.size()), my /= double(l.size());
  double sxy = 0, sxx = 0;
  for (auto [x, y] : l) sxy += (x - mx) * (y - my), sxx += (x - mx) * (x - mx);
  return sxx > 0 ? -sxy / sxx : NAN;
}

std::vector<std::pair<double, const SweepRun*>> equal_time_winners(
    const std::vector<SweepRun>& runs, const std::vector<double>& budgets) {
  std::vector<std::pair<double, const SweepRun*>> winners;
  for (double budget : budgets) {
    const SweepRun* best = nullptr;
    for (const SweepRun& r : runs)
      if (r.seconds <= budget && (!best || r.all.rmse < best->all.rmse)) best = &r;
    winners.emplace_back(budget, best);
  }
  return winners;
}

SweepNoise sweep_noise(const std::vector<SweepRun>& runs) {
  SweepNoise n;
  for (const SweepRun& r : runs)
    if (r.seconds > 0) n.spread = std::max(n.spread, (r.seconds_max - r.seconds_min) / r.seconds);
  std::vector<double> front;
  for (const SweepRun* r : pareto_front(runs)) front.push_back(r->seconds);
  std::sort(front.begin(), front.end());
  for (std::size_t i = 1; i < front.size(); ++i)
    if (front[i - 1] > 0) n.gap = std::min(n.gap, (front[i] - front[i - 1]) / front[i - 1]);
  return n;
}

}  // namespace shadelab
