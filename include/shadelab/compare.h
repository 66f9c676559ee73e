// Holding two images of one scene against each other, in linear RGB.
#pragma once

#include <cstddef>
#include <cstdint>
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

// A heat map of the per-pixel error over a faint grey copy of `a` (a pixel whose error is below
// kHeatMapFloor of the scale shows the scene's luminance, dimmed), the error from dark red
// through yellow to white at `full_scale` and above; below it, a colour bar from 0 to
// full_scale with its two values written under its ends (kHeatMapBar rows; the values where
// the image is wide enough).
constexpr int kHeatMapBar = 24;
constexpr double kHeatMapFloor = 0.01;
Image error_heat_map(const Image& a, const Image& b, double full_scale);
// The heat map's colour for error e of full scale s (e > 0): t = e/s, dark red at t → 0.
glm::vec3 heat_colour(double t);

}  // namespace shadelab
