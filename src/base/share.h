// Work shared between processes by its weight.
#pragma once

#include <vector>

namespace shadelab {

// Which of `parts` parts each item goes to, so that the heaviest part is light: the items
// heaviest first (ties: the lower index), each to the part that has the least weight so far
// (ties: the lower part) — Graham's rule, within 4/3 of the best split. Deterministic, so every
// process computes the same split from the same weights.
std::vector<int> share_by_weight(const std::vector<double>& weights, int parts);

}  // namespace shadelab
