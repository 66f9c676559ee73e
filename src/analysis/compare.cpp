#include "shadelab/compare.h"
#include "shadelab/image.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <fmt/format.h>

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
      const glm::vec3 pa = a.at(x, y), pb = b.at(x, y);
      if (!std::isfinite(pa.x + pa.y + pa.z) || !std::isfinite(pb.x + pb.y + pb.z)) {
        ++c.non_finite, ++c.over_threshold;
        continue;
      }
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
  const double counted = n + double(c.non_finite);
  c.over_fraction = counted > 0 ? double(c.over_threshold) / counted : 0.0;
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

glm::vec3 heat_colour(double t) {
  // black → red → yellow → white, each a third of the range, from a visible dark red.
  const float u = float(0.1 + 0.9 * std::clamp(t, 0.0, 1.0));
  return {std::min(1.f, 3.f * u), std::clamp(3.f * u - 1.f, 0.f, 1.f),
          std::clamp(3.f * u - 2.f, 0.f, 1.f)};
}

namespace {

// A 3×5 font of what a number is written with, a row a byte (bit 2 the left column).
int glyph_row(char c, int row) {
  static const char* const kGlyphs = "0123456789.e-+";
  static const unsigned char kRows[][5] = {
      {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
      {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7},
      {0, 0, 0, 0, 2}, {0, 7, 7, 4, 7}, {0, 0, 7, 0, 0}, {0, 2, 7, 2, 0}};
  const char* at = std::strchr(kGlyphs, c);
  return at && c ? kRows[at - kGlyphs][row] : 0;
}

// `text` in white at (x, y), each font pixel `scale` pixels; returns the width it took.
int draw_text(Image& im, int x, int y, const std::string& text, int scale) {
  for (std::size_t k = 0; k < text.size(); ++k)
    for (int row = 0; row < 5; ++row)
      for (int col = 0; col < 3; ++col)
        if (glyph_row(text[k], row) & (4 >> col))
          for (int dy = 0; dy < scale; ++dy)
            for (int dx = 0; dx < scale; ++dx) {
              const int px = x + int(k) * 4 * scale + col * scale + dx, py = y + row * scale + dy;
              if (px >= 0 && px < im.width && py >= 0 && py < im.height) im.at(px, py) = glm::vec3(1.f);
            }
  return int(text.size()) * 4 * scale;
}

}  // namespace

Image error_heat_map(const Image& a, const Image& b, double full_scale) {
  Image out(a.width, a.height + kHeatMapBar);
  const double inv = full_scale > 0 ? 1.0 / full_scale : 0.0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const glm::vec3 pa = a.at(x, y), pb = b.at(x, y);
      const double t = pixel_error(pa, pb) * inv;
      out.at(x, y) = t >= kHeatMapFloor || inv == 0.0
                         ? heat_colour(t)
                         : glm::vec3(0.06f * (0.2126f * pa.x + 0.7152f * pa.y + 0.0722f * pa.z));
    }
  // The bar: rows 4 … 11 below the image, 0 at the left to full_scale at the right.
  const int top = a.height + 4;
  for (int x = 0; x < a.width; ++x) {
    const glm::vec3 c = heat_colour(a.width > 1 ? double(x) / (a.width - 1) : 1.0);
    for (int y = top; y < top + 8; ++y) out.at(x, y) = c;
  }
  const std::string right = fmt::format("{:.2g}", full_scale);
  if (a.width >= 8 * int(right.size() + 3)) {  // room for both labels, 8 pixels a character
    draw_text(out, 1, top + 10, "0", 2);
    draw_text(out, a.width - 1 - int(right.size()) * 8, top + 10, right, 2);
  }
  return out;
}

ShadowComparison compare_shadows(const std::vector<float>& a, const std::vector<float>& b,
                                 int lights) {
  ShadowComparison c;
  if (lights <= 0 || a.size() != b.size() || a.empty()) return c;
  const std::size_t n = a.size() / std::size_t(lights);
  for (std::size_t i = 0; i < n; ++i) {
    if (a[i] < 0.f || b[i] < 0.f) continue;  // a miss in either
    ++c.samples;
    bool differs = false;
    for (int l = 0; l < lights; ++l)
      differs |= std::abs(a[std::size_t(l) * n + i] - b[std::size_t(l) * n + i]) > 1e-3f;
    c.differ += differs;
  }
  return c;
}

}  // namespace shadelab
