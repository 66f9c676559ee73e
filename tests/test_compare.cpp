// compare's metrics held to their definitions (compare.h) on constructed images whose answers
// are known in closed form — not to another run of the same code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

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
// green 0.65, blue 0); the map is the images' size. On a log scale (3 decades below full) the
// same middle colour is at full · 10^−1.5, near-dark red just over full / 1000, and below that
// the scene.
TEST(Compare, TheHeatMapShowsTheSceneAndTheErrorOnItsScale) {
  Image a(160, 8, glm::vec3(0.5f, 0.5f, 0.5f)), b = a;
  b.at(10, 2) = glm::vec3(0.75f, 0.5f, 0.5f);   // error 0.25: the full scale
  b.at(20, 2) = glm::vec3(0.5f, 0.375f, 0.5f);  // 0.125: half of it
  b.at(30, 2) = glm::vec3(0.5f, 0.5f, 0.5f + float(0.25 * std::pow(10.0, -1.5)));
  b.at(40, 2) = glm::vec3(0.5f + 0.0003f, 0.5f, 0.5f);  // just over full / 1000
  b.at(50, 2) = glm::vec3(0.5f + 0.0002f, 0.5f, 0.5f);  // under it
  const Image h = error_heat_map(a, b, HeatScale{false, 0.25});
  ASSERT_EQ(h.width, 160);
  ASSERT_EQ(h.height, 8);
  EXPECT_NEAR(h.at(0, 0).x, 0.06f * 0.5f, 1e-6f);
  EXPECT_EQ(h.at(0, 0).x, h.at(0, 0).z);
  EXPECT_EQ(h.at(10, 2), glm::vec3(1.f));
  EXPECT_NEAR(h.at(20, 2).x, 1.f, 1e-6f);
  EXPECT_NEAR(h.at(20, 2).y, 0.65f, 1e-5f);
  EXPECT_NEAR(h.at(20, 2).z, 0.f, 1e-6f);
  EXPECT_EQ(heat_colour(0.0), glm::vec3(0.3f, 0.f, 0.f));
  const Image l = error_heat_map(a, b, HeatScale{true, 0.25});
  EXPECT_EQ(l.at(10, 2), glm::vec3(1.f));
  EXPECT_NEAR(l.at(30, 2).x, 1.f, 1e-4f);
  EXPECT_NEAR(l.at(30, 2).y, 0.65f, 1e-3f);  // the error in float: 10⁻⁴ of a decade
  // 0.0003 is log10(1.2) / 3 of the way from 0.00025: u = 0.1 + 0.9 · that, red 3u.
  EXPECT_NEAR(l.at(40, 2).x, 3.0 * (0.1 + 0.9 * std::log10(1.2) / 3.0), 1e-3);
  EXPECT_EQ(l.at(40, 2).y, 0.f);
  EXPECT_NEAR(l.at(50, 2).x, 0.06f * 0.5f, 1e-4f);
  EXPECT_NEAR(l.at(50, 2).x, l.at(50, 2).z, 1e-4f);
}

// `compare -o d.exr --stats c.json` read back beside the two cores' images rendered on their
// own: every key of the stats is its definition recomputed from the images (compare.h); in the
// heat map each pixel's error recomputed from them (the largest channel difference) puts its
// colour at its place on the bar the file draws under the map, found from the file's pixels —
// the largest error at the bar's white end — for the default scale, --diff-scale E, log and
// log:E; a pixel under the scale's floor is the scene, grey.
TEST(Compare, TheHeatMapAndTheStatsAreTheirDefinitionsRecomputedFromTheImages) {
  test::TempDir dir;
  const std::string view = "--shading gouraud --width 200 --height 120";
  for (const char* core : {"scanline", "reference"}) {
    const test::CliResult r = test::run_cli(
        fmt::format("render {} --core {} -q -o {}", view, core, (dir / fmt::format("{}.exr", core)).string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const Image a = read_image((dir / "scanline.exr").string()), b = read_image((dir / "reference.exr").string());
  std::vector<double> error(a.pixels.size());
  double largest = 0;
  std::size_t worst = 0;
  for (std::size_t i = 0; i < error.size(); ++i) {
    for (int c = 0; c < 3; ++c)
      error[i] = std::max(error[i], std::abs(double(a.pixels[i][c]) - double(b.pixels[i][c])));
    if (error[i] > largest) largest = error[i], worst = i;
  }
  ASSERT_GT(largest, 1e-2);  // the triangles against the true surfaces
  struct Case {
    std::string flag;
    bool log;
    double full;
  };
  for (const Case& c : {Case{"", false, largest}, Case{"--diff-scale 0.02", false, 0.02},
                        Case{"--diff-scale log", true, largest},
                        Case{"--diff-scale log:0.5", true, 0.5}}) {
    SCOPED_TRACE(c.flag);
    const std::string out = (dir / "d.exr").string(), stats = (dir / "c.json").string();
    const test::CliResult r = test::run_cli(fmt::format(
        "compare {} --a scanline --b reference --fail 0.01 {} -o {} --stats {}", view, c.flag, out, stats));
    ASSERT_EQ(r.exit_code, 1) << r.err;  // over 0.01 % of the pixels are off by over 0.01
    // The scale it drew, as it prints it.
    const std::string said =
        c.log ? fmt::format("(heat map, log scale from {:.3g}, white = {:.3g})", c.full / 1000, c.full)
              : fmt::format("(heat map, white = {:.3g})", c.full);
    EXPECT_NE(r.out.find(said), std::string::npos) << r.out;
    // compare --stats, every key by name, against the figures recomputed from the two images.
    const nlohmann::json j = nlohmann::json::parse(test::read_bytes(stats));
    double sum = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
      for (int ch = 0; ch < 3; ++ch) {
        const double dv = double(a.pixels[i][ch]) - double(b.pixels[i][ch]);
        sum += dv * dv;
      }
    const double mse = sum / (3.0 * double(a.pixels.size()));
    std::vector<double> sorted = error;
    std::sort(sorted.begin(), sorted.end());
    const auto over = std::size_t(std::count_if(error.begin(), error.end(), [](double e) { return e > 0.01; }));
    EXPECT_NEAR(j.at("rmse").get<double>(), std::sqrt(mse), 1e-12);
    EXPECT_NEAR(j.at("psnr").get<double>(), 10.0 * std::log10(1.0 / mse), 1e-9);
    EXPECT_NEAR(j.at("max_error").get<double>(), largest, 1e-7);
    EXPECT_EQ(j.at("max_at"), (nlohmann::json{int(worst % 200), int(worst / 200)}));
    EXPECT_NEAR(j.at("p99").get<double>(), sorted[std::size_t(0.99 * double(sorted.size()))], 1e-7);
    EXPECT_EQ(j.at("over_threshold").get<std::size_t>(), over);
    EXPECT_NEAR(j.at("over_fraction").get<double>(), double(over) / double(error.size()), 1e-15);
    EXPECT_EQ(j.at("non_finite").get<int>(), 0);
    EXPECT_TRUE(j.at("visibility_agreement").is_null());  // the reference sees surfaces
    EXPECT_EQ(j.at("threshold").get<double>(), 0.01);
    EXPECT_EQ(j.at("pass").get<bool>(), false);
    EXPECT_TRUE(j.at("shadow_disagreement").is_null());
    EXPECT_EQ(j.at("a").at("core"), "scanline");
    EXPECT_EQ(j.at("b").at("core"), "reference");
    const Image d = read_image(out);
    ASSERT_EQ(d.width, 200);
    ASSERT_GT(d.height, 120);
    // The bar: the first row under the map that is not all black; its ends, its colours.
    int row = -1;
    for (int y = 120; y < d.height && row < 0; ++y)
      for (int x = 0; x < d.width; ++x)
        if (d.at(x, y) != glm::vec3(0.f)) row = y;
    ASSERT_GE(row, 0);
    row += 2;  // inside it
    int left = 0, right = d.width - 1;
    while (left < d.width && d.at(left, row) == glm::vec3(0.f)) ++left;
    while (right > 0 && d.at(right, row) == glm::vec3(0.f)) --right;
    ASSERT_GT(right - left, 100);
    EXPECT_EQ(d.at(right, row), glm::vec3(1.f));
    const double low = c.log ? c.full / 1000.0 : 0.01 * c.full;
    const auto place = [&](double e) {
      return std::clamp(c.log ? std::log10(e / low) / 3.0 : e / c.full, 0.0, 1.0);
    };
    const glm::vec3 top = d.at(right, row);
    EXPECT_LT(glm::length(d.pixels[worst] - (c.full <= largest ? top : d.at(int(std::lround(left + place(largest) * (right - left))), row))), 0.02f);
    std::size_t shown = 0, scene = 0;
    for (std::size_t i = 0; i < error.size(); ++i) {
      const glm::vec3 got = d.pixels[i];
      if (error[i] < low * 0.999) {
        ++scene;
        EXPECT_TRUE(got.x == got.z && got.y == got.z) << i;
        continue;
      }
      if (error[i] < low * 1.001) continue;  // on the floor: either
      ++shown;
      const int x = int(std::lround(left + place(error[i]) * (right - left)));
      // A column of the bar spans 2.7 / (right − left) of a channel; the EXR's rounding less.
      EXPECT_LT(glm::length(got - d.at(x, row)), 3.0f / float(right - left) + 0.01f)
          << i << " error " << error[i];
    }
    EXPECT_GT(shown, 50u);
    EXPECT_GT(scene, 1000u);
  }
}

// The rows of `bar` that hold white pixels, and their first and last column, in [x0, x1).
struct WhiteBox {
  int top = 1 << 30, bottom = -1, left = 1 << 30, right = -1;
};
WhiteBox white_box(const Image& bar, int y0, int y1, int x0, int x1) {
  WhiteBox w;
  for (int y = y0; y < y1; ++y)
    for (int x = std::max(0, x0); x < std::min(bar.width, x1); ++x)
      if (bar.at(x, y) == glm::vec3(1.f))
        w.top = std::min(w.top, y), w.bottom = std::max(w.bottom, y), w.left = std::min(w.left, x),
        w.right = std::max(w.right, x);
  return w;
}

// The colour bar of a 1280 × 720 map: the bar runs from dark red at `left` to white at `right`,
// a white tick under each labelled error at its place, labels 14 pixels tall (at least 12) that
// keep apart, the ends labelled "0" and the full scale, round values between; the quantity
// named. On a log scale the ticks are the ends and the powers of ten between.
TEST(Compare, TheColourBarHasLegibleTicksAndNamesItsQuantity) {
  const HeatScale linear{false, 0.004}, log{true, 0.004};
  const HeatBar lb = heat_bar_layout(1280, 720, linear);
  const std::vector<double> want = {0, 0.0005, 0.001, 0.0015, 0.002, 0.0025, 0.003, 0.0035, 0.004};
  ASSERT_EQ(lb.ticks.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(lb.ticks[i], want[i], 1e-12) << i;
  EXPECT_NE(lb.name.find("ERROR = LARGEST |A - B| OF R, G, B"), std::string::npos);
  const HeatBar gb = heat_bar_layout(1280, 720, log);
  const std::vector<double> decades = {4e-6, 1e-5, 1e-4, 1e-3, 0.004};
  ASSERT_EQ(gb.ticks.size(), decades.size());
  for (std::size_t i = 0; i < decades.size(); ++i)
    EXPECT_NEAR(gb.ticks[i] / decades[i], 1.0, 1e-9) << i;
  EXPECT_NE(gb.name.find("LOG SCALE"), std::string::npos);

  for (const auto& [layout, scale] : {std::pair{lb, linear}, {gb, log}}) {
    const Image bar = heat_map_bar(layout, scale);
    ASSERT_EQ(bar.width, 1280);
    const int y = (layout.top + layout.bottom) / 2;
    EXPECT_EQ(bar.at(layout.left, y), heat_colour(0.0));
    EXPECT_EQ(bar.at(layout.right, y), glm::vec3(1.f));
    EXPECT_EQ(bar.at(layout.left - 1, y), glm::vec3(0.f));
    int previous_right = -1;
    for (double v : layout.ticks) {
      const int at = int(std::lround(layout.column(v, scale)));
      EXPECT_EQ(bar.at(at, layout.bottom), glm::vec3(1.f)) << v;  // its tick mark
      // Its label: the white pixels under the tick, between it and the next ones.
      const WhiteBox label = white_box(bar, layout.bottom + 4, layout.bottom + 24, at - 40, at + 41);
      EXPECT_GE(label.bottom - label.top + 1, 12) << v;
      EXPECT_GT(label.left, previous_right + 4) << v;  // apart from the one before
      previous_right = label.right;
    }
    const WhiteBox name = white_box(bar, layout.bottom + 24, bar.height, 0, bar.width);
    EXPECT_GE(name.bottom - name.top + 1, 12);
    EXPECT_GT(name.right - name.left, 200);
  }
  // A 360-row map's bar writes in 7-pixel text; one too narrow for labels has the bar alone.
  EXPECT_EQ(heat_bar_layout(640, 360, linear).unit, 1);
  const HeatBar narrow = heat_bar_layout(20, 360, linear);
  EXPECT_TRUE(narrow.ticks.empty() && narrow.name.empty());
  EXPECT_EQ(narrow.left, 0);
  EXPECT_EQ(narrow.right, 19);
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
