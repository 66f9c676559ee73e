#include "shadelab/compare.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "shadelab/error.h"

namespace shadelab {

double pixel_error(const glm::vec3& a, const glm::vec3& b) {
  const glm::vec3 d = glm::abs(a - b);
  return double(std::max({d.x, d.y, d.z}));
}

// Hand-written: OpenImageIO's ImageBufAlgo::compare has no pixel mask and no percentile.
Comparison compare_images(const Image& a, const Image& b, double threshold,
                          const std::vector<std::uint32_t>& prims_a,
                          const std::vector<std::uint32_t>& prims_b,
                          const std::vector<std::uint8_t>* mask) {
  if (a.width != b.width || a.height != b.height)
    throw RunError("compare: the images differ in size");
  Comparison c;
  double sum_sq = 0;
  std::vector<float> errors;
  errors.reserve(a.pixels.size());
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (mask && !(*mask)[std::size_t(y) * a.width + x]) continue;
      const glm::dvec3 d = glm::dvec3(a.at(x, y)) - glm::dvec3(b.at(x, y));
      sum_sq += glm::dot(d, d);
      const double e = pixel_error(a.at(x, y), b.at(x, y));
      errors.push_back(float(e));
      if (e > c.max_error) c.max_error = e, c.max_x = x, c.max_y = y;
      if (e > threshold) ++c.over_threshold;
    }
  const double n = double(errors.size());
  const double mse = n > 0 ? sum_sq / (3.0 * n) : 0.0;
  c.rmse = std::sqrt(mse);
  c.psnr = mse > 0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
  c.over_fraction = n > 0 ? double(c.over_threshold) / n : 0.0;
  if (!errors.empty()) {
    const std::size_t k = std::min(errors.size() - 1, std::size_t(0.99 * n));
    std::nth_element(errors.begin(), errors.begin() + std::ptrdiff_t(k), errors.end());
    c.p99 = errors[k];
  }
  if (!prims_a.empty() && prims_a.size() == prims_b.size()) {
    std::size_t same = 0;
    for (std::size_t i = 0; i < prims_a.size(); ++i) same += prims_a[i] == prims_b[i];
    c.visibility_agreement = double(same) / double(prims_a.size());
  }
  return c;
}

Image error_heat_map(const Image& a, const Image& b, double full_scale) {
  Image out(a.width, a.height);
  const double inv = full_scale > 0 ? 1.0 / full_scale : 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    const float t = float(std::clamp(pixel_error(a.pixels[i], b.pixels[i]) * inv, 0.0, 1.0));
    // black → red → yellow → white, each a third of the range
    out.pixels[i] = glm::vec3(std::min(1.f, 3.f * t), std::clamp(3.f * t - 1.f, 0.f, 1.f),
                              std::clamp(3.f * t - 2.f, 0.f, 1.f));
  }
  return out;
}

}  // namespace shadelab
