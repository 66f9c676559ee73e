// compare's metrics held to their definitions (compare.h) on constructed images whose answers
// are known in closed form — not to another run of the same code.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include <fmt/format.h>

#include "shadelab/compare.h"
#include "shadelab/image.h"
#include "shadelab/render.h"
#include "util.h"

namespace shadelab {
namespace {

// 1000 pixels (40 × 25): pixel i differs by e_i = (i + 1)/1000 in one channel (i mod 3), up or
// down, and agrees in the other two.
constexpr int kW = 40, kH = 25, kN = kW * kH;

double e_of(int i) { return (i + 1) / 1000.0; }

void constructed(Image& a, Image& b) {
  a = Image(kW, kH), b = Image(kW, kH);
  for (int i = 0; i < kN; ++i) {
    a.pixels[i] = glm::vec3(0.5f);
    b.pixels[i] = glm::vec3(0.5f);
    b.pixels[i][i % 3] += float((i % 2 ? -1 : 1) * e_of(i) / 2);
    a.pixels[i][i % 3] -= float((i % 2 ? -1 : 1) * e_of(i) / 2);
  }
}

TEST(Compare, MetricsAreTheirDefinitionsOnAConstructedImage) {
  Image a, b;
  constructed(a, b);
  const Comparison c = compare_images(a, b, 0.5);
  // MSE over every channel of every pixel: Σ e² / (3n), Σ_{k=1..n} k² = n(n+1)(2n+1)/6.
  const double n = kN, sum_k2 = n * (n + 1) * (2 * n + 1) / 6;
  const double mse = sum_k2 / 1e6 / (3 * n);
  EXPECT_NEAR(c.rmse, std::sqrt(mse), 1e-6 * std::sqrt(mse));
  EXPECT_NEAR(c.psnr, 10 * std::log10(1 / mse), 1e-5);
  EXPECT_NEAR(c.max_error, 1.0, 1e-6);  // the last pixel's
  EXPECT_EQ(c.max_x, kW - 1);
  EXPECT_EQ(c.max_y, kH - 1);
  // p99: the error at rank ⌊0.99 n⌋ (from 0) of the sorted errors: e_990 = 991/1000.
  EXPECT_NEAR(c.p99, 0.991, 1e-6);
  // Over the threshold 0.5: e_i > 0.5 for i ≥ 500.
  EXPECT_EQ(c.over_threshold, 500u);
  EXPECT_DOUBLE_EQ(c.over_fraction, 0.5);
  EXPECT_EQ(c.visibility_agreement, 1.0);  // no primitives given
}

TEST(Compare, IdenticalImagesHaveNoErrorAndAnInfinitePsnr) {
  Image a, b;
  constructed(a, b);
  const Comparison c = compare_images(a, a, 0.0);
  EXPECT_EQ(c.rmse, 0.0);
  EXPECT_TRUE(std::isinf(c.psnr) && c.psnr > 0);
  EXPECT_EQ(c.max_error, 0.0);
  EXPECT_EQ(c.p99, 0.0);
  EXPECT_EQ(c.over_threshold, 0u);
}

// With a mask only the flagged pixels count: the even ones, e = 1/1000, 3/1000, …, 999/1000.
TEST(Compare, AMaskCountsOnlyItsPixels) {
  Image a, b;
  constructed(a, b);
  std::vector<std::uint8_t> mask(kN);
  for (int i = 0; i < kN; i += 2) mask[i] = 1;
  const Comparison c = compare_images(a, b, 0.5, {}, {}, &mask);
  const double m = kN / 2;  // Σ_{j<m} (2j+1)² = m(2m−1)(2m+1)/3
  const double mse = m * (2 * m - 1) * (2 * m + 1) / 3 / 1e6 / (3 * m);
  EXPECT_NEAR(c.rmse, std::sqrt(mse), 1e-6 * std::sqrt(mse));
  EXPECT_NEAR(c.max_error, 0.999, 1e-6);
  EXPECT_NEAR(c.p99, (2 * 495 + 1) / 1000.0, 1e-6);  // rank ⌊0.99 · 500⌋ = 495
  EXPECT_EQ(c.over_threshold, 250u);                  // 501/1000 … 999/1000
  EXPECT_DOUBLE_EQ(c.over_fraction, 0.5);
}

// Visibility agreement: the fraction of samples whose primitives are equal (a miss equal to a
// miss), counted over the samples, not the pixels.
TEST(Compare, VisibilityAgreementIsTheFractionOfSamplesThatSawTheSame) {
  Image a(2, 1), b(2, 1);
  const std::uint32_t miss = 0xffffffffu;
  const std::vector<std::uint32_t> pa = {1, 2, 3, miss, miss, 7, 8, 9};
  const std::vector<std::uint32_t> pb = {1, 2, 4, miss, 5, 7, 8, 0};
  EXPECT_DOUBLE_EQ(compare_images(a, b, 0.1, pa, pb).visibility_agreement, 5.0 / 8.0);
}

// --repeat's figures from known times: the warm-up (frame 1) is reported apart and left out of
// the median and the minimum.
TEST(RepeatTimes, TheWarmUpIsLeftOutOfTheMedianAndTheMinimum) {
  Frame f;
  set_frame_times(f, {5.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(f.frames, 4);
  EXPECT_EQ(f.render_first_seconds, 5.0);
  EXPECT_EQ(f.render_seconds, 2.0);  // the median of 1, 3, 2
  EXPECT_EQ(f.render_min_seconds, 1.0);
  set_frame_times(f, {0.5, 4.0, 6.0, 8.0, 7.0});
  EXPECT_EQ(f.render_seconds, 6.5);  // of four: the mean of the middle two
  EXPECT_EQ(f.render_min_seconds, 4.0);  // not the warm-up's 0.5
  set_frame_times(f, {3.0});
  EXPECT_EQ(f.frames, 1);
  EXPECT_EQ(f.render_seconds, 3.0);
  EXPECT_EQ(f.render_min_seconds, 3.0);
  EXPECT_EQ(f.render_first_seconds, 3.0);
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The heat map in closed form: a pixel without error is the first image's luminance dimmed to
// 6 %, one at the full scale white, one at half of it the colour map's middle (u = 0.55: red 1,
// green 0.65, blue 0); below, the bar runs from the map's dark red to white, with its values.
TEST(Compare, TheHeatMapShowsTheSceneTheErrorAndItsScale) {
  Image a(160, 8, glm::vec3(0.5f, 0.5f, 0.5f)), b = a;
  b.at(10, 2) = glm::vec3(0.75f, 0.5f, 0.5f);   // error 0.25: the full scale
  b.at(20, 2) = glm::vec3(0.5f, 0.375f, 0.5f);  // 0.125: half of it
  const Image h = error_heat_map(a, b, 0.25);
  ASSERT_EQ(h.width, 160);
  ASSERT_EQ(h.height, 8 + kHeatMapBar);
  EXPECT_NEAR(h.at(0, 0).x, 0.06f * 0.5f, 1e-6f);
  EXPECT_EQ(h.at(0, 0).x, h.at(0, 0).z);
  EXPECT_EQ(h.at(10, 2), glm::vec3(1.f));
  EXPECT_NEAR(h.at(20, 2).x, 1.f, 1e-6f);
  EXPECT_NEAR(h.at(20, 2).y, 0.65f, 1e-5f);
  EXPECT_NEAR(h.at(20, 2).z, 0.f, 1e-6f);
  EXPECT_EQ(heat_colour(0.0), glm::vec3(0.3f, 0.f, 0.f));
  const int bar = 8 + 4;
  EXPECT_EQ(h.at(0, bar), heat_colour(0.0));
  EXPECT_EQ(h.at(159, bar), glm::vec3(1.f));
  std::size_t label = 0;  // white font pixels under the bar: "0" and "0.25"
  for (int y = bar + 10; y < h.height; ++y)
    for (int x = 0; x < h.width; ++x) label += h.at(x, y) == glm::vec3(1.f);
  EXPECT_GT(label, 20u);
  // --diff-scale fixes the scale the command line's heat map is drawn to.
  test::TempDir dir;
  const test::CliResult r = test::run_cli(fmt::format(
      "compare --width 96 --height 54 --diff-scale 0.001 -o {}", (dir / "d.png").string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(heat map, white = 0.001)"), std::string::npos) << r.out;
  EXPECT_EQ(read_image((dir / "d.png").string()).height, 54 + kHeatMapBar);
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// compare_shadows on visibilities made by hand (the agreement suite relies on it): misses in
// either frame do not count, a sample differs when any light's visibility is more than 10⁻³
// apart, and the lights' arrays follow one another.
TEST(Compare, ShadowDisagreementCountsTheSamplesBothHitThatSeeALightDifferently) {
  // Two lights × 5 samples: sample 0 agrees, 1 differs in light 1 only, 2 is a miss in b,
  // 3 differs by 5·10⁻⁴ (not counted), 4 is a PCF fraction apart in light 0.
  const std::vector<float> a = {1, 0, 1, 0.5f, 0.25f, /* light 1 */ 0, 1, 1, 1, 1};
  const std::vector<float> b = {1, 0, -1, 0.5005f, 0.75f, /* light 1 */ 0, 0, -1, 1, 1};
  const ShadowComparison c = compare_shadows(a, b, 2);
  EXPECT_EQ(c.samples, 4u);
  EXPECT_EQ(c.differ, 2u);
  EXPECT_DOUBLE_EQ(c.fraction(), 0.5);
  EXPECT_EQ(compare_shadows(a, b, 0).samples, 0u);  // no shadowing light
  EXPECT_EQ(compare_shadows(a, {}, 2).samples, 0u);  // one frame without shadows
}

}  // namespace
}  // namespace shadelab
