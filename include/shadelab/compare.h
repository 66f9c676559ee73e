// Holding two images of one scene against each other, in linear RGB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace shadelab {
struct Image;  // shadelab/image.h
}  // namespace shadelab

namespace shadelab {

struct Comparison {
  double rmse = 0;                 // over every channel of every pixel
  double psnr = 0;                 // 10·log10(1 / MSE), peak 1; infinite when the images are equal
  double max_error = 0;            // the largest per-pixel error
  int max_x = 0, max_y = 0;        // where it is
  double p99 = 0;                  // the 99th percentile of the per-pixel error: the error at
                                   // rank ⌊0.99 n⌋ (from 0) of the n sorted (the largest, n ≤ 100)
  std::size_t over_threshold = 0;  // pixels whose error exceeds the threshold, or not finite
  std::size_t non_finite = 0;      // pixels with a NaN or infinite channel in either image: each
                                   // is over the threshold, and left out of the other figures
  double over_fraction = 0;        // … as a fraction of all pixels
  double visibility_agreement = 1;  // samples where both saw the same triangle, or both nothing
};

// A pixel's error: the largest absolute difference over its three channels.
double pixel_error(const glm::vec3& a, const glm::vec3& b);

// prims_a and prims_b may be empty (then visibility_agreement is left at 1). With `mask`
// (a flag per pixel), only the flagged pixels count in the errors and fractions.
Comparison compare_images(const Image& a, const Image& b, double threshold,
                          const std::vector<std::uint32_t>& prims_a = {},
                          const std::vector<std::uint32_t>& prims_b = {},
                          const std::vector<std::uint8_t>* mask = nullptr);

// How two frames' shadows differ (Frame::shadows of each, the same lights and samples): of the
// samples both hit (a miss is −1), how many see some shadowing light differently — visibilities
// apart by more than 10⁻³, so that a filtered map's fraction counts only where it differs.
struct ShadowComparison {
  std::size_t samples = 0, differ = 0;
  double fraction() const { return samples ? double(differ) / double(samples) : 0.0; }
};
ShadowComparison compare_shadows(const std::vector<float>& a, const std::vector<float>& b,
                                 int lights);

// How a heat map turns an error into a place t ∈ [0, 1] on its colour bar: linearly, t = e / full;
// or (log) t = log10(e / low) / kHeatMapDecades from low = full · 10^−kHeatMapDecades, for a map
// whose worst pixel dwarfs the rest. `full` is the error shown white.
constexpr double kHeatMapDecades = 3;
struct HeatScale {
  bool log = false;
  double full = 0;
  double low() const;                 // the least error that shows: kHeatMapFloor·full, or low
  double place(double error) const;   // t, clamped to [0, 1]
  double error_at(double t) const;    // its inverse, on [0, 1]
};

// A heat map of the per-pixel error over a faint grey copy of `a`, the size of the images: a
// pixel whose error is below scale.low() shows the scene's luminance dimmed to 6 %; the others
// take heat_colour of their place, from dark red through yellow to white at `full` and above.
constexpr double kHeatMapFloor = 0.01;
Image error_heat_map(const Image& a, const Image& b, const HeatScale& scale);
// The heat map's colour at place t: black → red → yellow → white, from a visible dark red.
glm::vec3 heat_colour(double t);

// The colour bar that goes with a heat map `width` × `map_height`, on black: the bar itself
// (place 0 at column `left`, place 1 at `right`, in rows [top, bottom)); under it white ticks
// with their errors written (the ends always, round values between them where they fit), and
// under those the quantity's name. Its text is a 5×7 font, each font pixel `unit` pixels square:
// 2 on a 720-row map (14-pixel text), 1 from 360 rows down, 3 from 1080 up.
struct HeatBar {
  int width = 0, height = 0, unit = 1;
  int left = 0, right = 0, top = 0, bottom = 0;
  std::vector<double> ticks;  // the errors labelled, left to right
  std::string name;
  int name_x = 0;  // where the name starts: under the first label's left end
  double column(double error, const HeatScale& scale) const;  // where a tick's error sits
};
HeatBar heat_bar_layout(int width, int map_height, const HeatScale& scale);
Image heat_map_bar(const HeatBar& bar, const HeatScale& scale);
// `map` with `bar` under it, as `compare -o` writes it.
Image stack_heat_map(const Image& map, const Image& bar);

}  // namespace shadelab
