#include "base/share.h"

#include <algorithm>
#include <numeric>

namespace shadelab {

std::vector<int> share_by_weight(const std::vector<double>& weights, int parts) {
  std::vector<std::size_t> order(weights.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return weights[a] > weights[b]; });
  std::vector<double> load(std::size_t(std::max(parts, 1)), 0.0);
  std::vector<int> part_of(weights.size(), 0);
  for (std::size_t item : order) {
    const std::size_t least = std::size_t(std::min_element(load.begin(), load.end()) - load.begin());
    part_of[item] = int(least);
    load[least] += weights[item];
  }
  return part_of;
}

}  // namespace shadelab
