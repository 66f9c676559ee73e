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

double HeatScale::low() const {
  return log ? full * std::pow(10.0, -kHeatMapDecades) : kHeatMapFloor * full;
}

double HeatScale::place(double error) const {
  if (!(full > 0)) return error > 0 ? 1.0 : 0.0;
  const double t = log ? std::log10(error / low()) / kHeatMapDecades : error / full;
  return std::clamp(t, 0.0, 1.0);  // log10(0) = −∞ clamps to 0
}

double HeatScale::error_at(double t) const {
  return log ? low() * std::pow(10.0, t * kHeatMapDecades) : t * full;
}

glm::vec3 heat_colour(double t) {
  // black → red → yellow → white, each a third of the range, from a visible dark red.
  const float u = float(0.1 + 0.9 * std::clamp(t, 0.0, 1.0));
  return {std::min(1.f, 3.f * u), std::clamp(3.f * u - 1.f, 0.f, 1.f),
          std::clamp(3.f * u - 2.f, 0.f, 1.f)};
}

Image error_heat_map(const Image& a, const Image& b, const HeatScale& scale) {
  if (a.width != b.width || a.height != b.height)
    throw RunError("heat map: the images differ in size");
  Image out(a.width, a.height);
  const double low = scale.low();
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const glm::vec3 pa = a.at(x, y), pb = b.at(x, y);
      const double e = pixel_error(pa, pb);
      out.at(x, y) = e >= low && e > 0
                         ? heat_colour(scale.place(e))
                         : glm::vec3(0.06f * (0.2126f * pa.x + 0.7152f * pa.y + 0.0722f * pa.z));
    }
  return out;
}

namespace {

// A 5×7 font of what the bar writes, a row a byte (bit 4 the left column); other characters
// are blank.
int glyph_row(char c, int row) {
  static const char kChars[] = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ.,-+=|():/%";
  static const unsigned char kRows[][7] = {
      {14, 17, 19, 21, 25, 17, 14}, {4, 12, 4, 4, 4, 4, 14},     {14, 17, 1, 2, 4, 8, 31},
      {31, 2, 4, 2, 1, 17, 14},     {2, 6, 10, 18, 31, 2, 2},    {31, 16, 30, 1, 1, 17, 14},
      {6, 8, 16, 30, 17, 17, 14},   {31, 1, 2, 4, 8, 8, 8},      {14, 17, 17, 14, 17, 17, 14},
      {14, 17, 17, 15, 1, 2, 12},   {14, 17, 17, 31, 17, 17, 17}, {30, 17, 17, 30, 17, 17, 30},
      {14, 17, 16, 16, 16, 17, 14}, {28, 18, 17, 17, 17, 18, 28}, {31, 16, 16, 30, 16, 16, 31},
      {31, 16, 16, 30, 16, 16, 16}, {14, 17, 16, 23, 17, 17, 15}, {17, 17, 17, 31, 17, 17, 17},
      {14, 4, 4, 4, 4, 4, 14},      {7, 2, 2, 2, 2, 18, 12},     {17, 18, 20, 24, 20, 18, 17},
      {16, 16, 16, 16, 16, 16, 31}, {17, 27, 21, 21, 17, 17, 17}, {17, 17, 25, 21, 19, 17, 17},
      {14, 17, 17, 17, 17, 17, 14}, {30, 17, 17, 30, 16, 16, 16}, {14, 17, 17, 17, 21, 18, 13},
      {30, 17, 17, 30, 20, 18, 17}, {15, 16, 16, 14, 1, 1, 30},  {31, 4, 4, 4, 4, 4, 4},
      {17, 17, 17, 17, 17, 17, 14}, {17, 17, 17, 17, 17, 10, 4}, {17, 17, 17, 21, 21, 21, 10},
      {17, 17, 10, 4, 10, 17, 17},  {17, 17, 17, 10, 4, 4, 4},   {31, 1, 2, 4, 8, 16, 31},
      {0, 0, 0, 0, 0, 12, 12},      {0, 0, 0, 0, 12, 4, 8},      {0, 0, 0, 31, 0, 0, 0},
      {0, 4, 4, 31, 4, 4, 0},       {0, 0, 31, 0, 31, 0, 0},     {4, 4, 4, 4, 4, 4, 4},
      {2, 4, 8, 8, 8, 4, 2},        {8, 4, 2, 2, 2, 4, 8},       {0, 12, 12, 0, 12, 12, 0},
      {0, 1, 2, 4, 8, 16, 0},       {24, 25, 2, 4, 8, 19, 3}};
  static_assert(sizeof(kRows) / sizeof(kRows[0]) == sizeof(kChars) - 1);
  const char* at = c ? std::strchr(kChars, c) : nullptr;
  return at ? kRows[at - kChars][row] : 0;
}

// A character's advance, and a text's width, in pixels at `unit` pixels a font pixel.
int advance(int unit) { return 6 * unit; }
int text_width(const std::string& text, int unit) {
  return text.empty() ? 0 : int(text.size()) * advance(unit) - unit;
}

// `text` in white with its top left at (x, y), clipped to the image.
void draw_text(Image& im, int x, int y, const std::string& text, int unit) {
  for (std::size_t k = 0; k < text.size(); ++k)
    for (int row = 0; row < 7; ++row)
      for (int col = 0; col < 5; ++col)
        if (glyph_row(text[k], row) & (16 >> col))
          for (int dy = 0; dy < unit; ++dy)
            for (int dx = 0; dx < unit; ++dx) {
              const int px = x + int(k) * advance(unit) + col * unit + dx, py = y + row * unit + dy;
              if (px >= 0 && px < im.width && py >= 0 && py < im.height) im.at(px, py) = glm::vec3(1.f);
            }
}

// A tick's error as the bar writes it: three significant digits, an exponent without its zeros
// (1E-5), in the font's capitals.
std::string tick_label(double v) {
  std::string s = fmt::format("{:.3g}", v);
  const std::size_t e = s.find('e');
  if (e != std::string::npos) {
    const std::string mantissa = s.substr(0, e);
    const int exponent = std::stoi(s.substr(e + 1));
    s = fmt::format("{}E{}", mantissa, exponent);
  }
  return s;
}

// The round errors between the ends: for a linear scale the multiples of the smallest of
// 1, 2, 5 × 10^k whose labels keep `gap` pixels apart; for a log scale the powers of ten.
std::vector<double> inner_ticks(const HeatBar& bar, const HeatScale& scale, int gap) {
  std::vector<double> out;
  if (!(scale.full > 0)) return out;
  const auto fits = [&](const std::vector<double>& ticks) {
    double last_right = bar.left + 0.5 * text_width(tick_label(scale.error_at(0.0)), bar.unit);
    for (double v : ticks) {
      const double half = 0.5 * text_width(tick_label(v), bar.unit), at = bar.column(v, scale);
      if (at - half < last_right + gap) return false;
      last_right = at + half;
    }
    return last_right + gap <= bar.right - 0.5 * text_width(tick_label(scale.full), bar.unit);
  };
  if (scale.log) {
    for (double p = std::ceil(std::log10(scale.low()) + 1e-9); std::pow(10.0, p) < scale.full * (1 - 1e-9); ++p)
      out.push_back(std::pow(10.0, p));
    return fits(out) ? out : std::vector<double>();
  }
  const double decade = std::pow(10.0, std::floor(std::log10(scale.full)) - 2);
  for (double d = decade; d <= scale.full * 10; d *= 10)
    for (double m : {1.0, 2.0, 5.0}) {
      std::vector<double> ticks;
      for (int k = 1; k * m * d < scale.full * (1 - 1e-9) && ticks.size() < 64; ++k)
        ticks.push_back(k * m * d);
      if (ticks.size() < 64 && fits(ticks)) return ticks;
    }
  return out;
}

}  // namespace

double HeatBar::column(double error, const HeatScale& scale) const {
  return left + scale.place(error) * (right - left);
}

HeatBar heat_bar_layout(int width, int map_height, const HeatScale& scale) {
  HeatBar bar;
  bar.width = width;
  const int u = std::clamp(int(std::lround(map_height / 360.0)), 1, 3);
  bar.unit = u;
  bar.top = 2 * u, bar.bottom = 10 * u;  // the bar, 8 font pixels tall
  bar.height = 32 * u;                   // ticks, their labels and the name under it
  const std::string lo = tick_label(scale.error_at(0.0)), hi = tick_label(scale.full);
  const int margin = std::max(text_width(lo, u), text_width(hi, u)) / 2 + 2 * u;
  bar.left = margin, bar.right = width - 1 - margin;
  bar.name_x = bar.left - text_width(lo, u) / 2;
  if (bar.right - bar.left < 2 * margin) {  // too narrow to write on: the bar alone
    bar.left = 0, bar.right = std::max(0, width - 1);
    return bar;
  }
  bar.ticks.push_back(scale.error_at(0.0));
  for (double v : inner_ticks(bar, scale, 3 * advance(u))) bar.ticks.push_back(v);
  bar.ticks.push_back(scale.full);
  const std::string what = "ERROR = LARGEST |A - B| OF R, G, B";
  for (const std::string& name : {what + (scale.log ? ", LOG SCALE" : ", LINEAR SCALE"), what,
                                  std::string(scale.log ? "ERROR, LOG" : "ERROR")})
    if (text_width(name, u) <= width - 2 * u) {
      bar.name = name;
      break;
    }
  return bar;
}

Image heat_map_bar(const HeatBar& bar, const HeatScale& scale) {
  Image out(bar.width, bar.height);
  const int u = bar.unit;
  for (int x = bar.left; x <= bar.right; ++x) {
    const glm::vec3 c = heat_colour(bar.right > bar.left ? double(x - bar.left) / (bar.right - bar.left) : 1.0);
    for (int y = bar.top; y < bar.bottom; ++y) out.at(x, y) = c;
  }
  for (double v : bar.ticks) {
    const int at = int(std::lround(bar.column(v, scale)));
    for (int y = bar.bottom; y < bar.bottom + 2 * u; ++y)
      for (int x = at - u / 2; x < at - u / 2 + u; ++x)
        if (x >= 0 && x < out.width) out.at(x, y) = glm::vec3(1.f);
    const std::string label = tick_label(v);
    draw_text(out, at - text_width(label, u) / 2, bar.bottom + 3 * u, label, u);
  }
  draw_text(out, bar.name_x, bar.bottom + 13 * u, bar.name, u);
  return out;
}

Image stack_heat_map(const Image& map, const Image& bar) {
  if (map.width != bar.width) throw RunError("heat map: the bar is not the map's width");
  Image out(map.width, map.height + bar.height);
  std::copy(map.pixels.begin(), map.pixels.end(), out.pixels.begin());
  std::copy(bar.pixels.begin(), bar.pixels.end(), out.pixels.begin() + std::ptrdiff_t(map.pixels.size()));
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
