// The sweep's analysis (sweep.h) on runs whose answers are known by construction.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "analysis/sweep.h"
#include "base/stats.h"
#include "shadelab/image.h"
#include "shadelab/names.h"
#include "tile/hits.h"
#include "util.h"

namespace shadelab {
namespace {

SweepRun run(double seconds, double rmse) {
  SweepRun r;
  r.c = {8, ShadingMode::Flat, Core::Raycast, Interp::Perspective, 1};
  r.seconds = seconds;
  r.all.rmse = rmse;
  return r;
}

TEST(Sweep, CombinationsLeaveOutScreenSpaceRayCasting) {
  const auto combos = sweep_combinations({4, 8}, {ShadingMode::Gouraud}, {Core::Raycast, Core::Scanline},
                                         {Interp::Perspective, Interp::Screen}, {1, 4});
  // 2 tessellations × (ray-cast perspective + scanline × 2 interps) × 2 spp.
  ASSERT_EQ(combos.size(), 2u * 3u * 2u);
  for (const SweepCombination& c : combos)
    EXPECT_FALSE(c.core == Core::Raycast && c.interp == Interp::Screen);
  EXPECT_EQ(combos.front().tessellation, 4);  // tessellation outermost
  EXPECT_EQ(combos.back().tessellation, 8);
  EXPECT_EQ(combos[combos.size() / 2].tessellation, 8);
}

TEST(Sweep, ParetoFrontKeepsOnlyUndominatedRuns) {
  // (time, error): b is dominated by a (slower and worse); c is the fastest; d the most accurate;
  // e ties a's time with a worse error.
  const std::vector<SweepRun> runs = {run(2, 0.2), run(3, 0.3), run(1, 0.5), run(5, 0.05),
                                      run(2, 0.25)};
  const std::vector<const SweepRun*> front = pareto_front(runs);
  ASSERT_EQ(front.size(), 3u);
  EXPECT_EQ(front[0], &runs[0]);
  EXPECT_EQ(front[1], &runs[2]);
  EXPECT_EQ(front[2], &runs[3]);
}

// The front's definition (docs/performance.md) on ties: of runs tied in RMSE the faster stays;
// of runs tied in time the more accurate; runs tied in both all stay, in the runs' order.
TEST(Sweep, TheParetoFrontOfTiedRuns) {
  const auto front_of = [](const std::vector<SweepRun>& runs) {
    std::vector<std::size_t> at;
    for (const SweepRun* r : pareto_front(runs)) at.push_back(std::size_t(r - runs.data()));
    return at;
  };
  // Tied in error: 0.1 at 2 s and at 3 s; the 3 s one goes, the 1 s / 0.5 one stays.
  EXPECT_EQ(front_of({run(3, 0.1), run(2, 0.1), run(1, 0.5)}), (std::vector<std::size_t>{1, 2}));
  // Tied in time: 2 s at 0.1 and at 0.3; the worse goes.
  EXPECT_EQ(front_of({run(2, 0.3), run(2, 0.1), run(4, 0.05)}), (std::vector<std::size_t>{1, 2}));
  // Tied in both: both stay, and a run they both beat goes.
  EXPECT_EQ(front_of({run(2, 0.1), run(5, 0.2), run(2, 0.1)}), (std::vector<std::size_t>{0, 2}));
  // One run is its own front; none is an empty one.
  EXPECT_EQ(front_of({run(1, 1)}), (std::vector<std::size_t>{0}));
  EXPECT_TRUE(front_of({}).empty());
}

TEST(Sweep, ConvergenceOrderOfAnExactPowerLaw) {
  std::vector<std::pair<double, double>> pts;
  for (double t : {4.0, 8.0, 16.0, 32.0}) pts.emplace_back(t, 3.0 / (t * t));
  EXPECT_NEAR(convergence_order(pts), 2.0, 1e-12);
  pts.emplace_back(64.0, 0.0);  // an exact run carries no slope: left out
  EXPECT_NEAR(convergence_order(pts), 2.0, 1e-12);
  EXPECT_TRUE(std::isnan(convergence_order({{4.0, 0.1}})));
}

TEST(Sweep, EqualTimeWinnersTakeTheLeastErrorWithinEachBudget) {
  const std::vector<SweepRun> runs = {run(0.005, 0.3), run(0.02, 0.1), run(0.08, 0.01)};
  const auto w = equal_time_winners(runs, {0.001, 0.010, 0.030, 0.100});
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w[0].second, nullptr);
  EXPECT_EQ(w[1].second, &runs[0]);
  EXPECT_EQ(w[2].second, &runs[1]);
  EXPECT_EQ(w[3].second, &runs[2]);
}

TEST(Sweep, InteriorIsWhereEverySampleSeesTheReferencesObject) {
  // Two objects: triangles [0, 10) and [10, 20). Four pixels at 2 spp.
  const std::vector<std::uint32_t> object_first = {0, 10, 20};
  const std::vector<int> reference = {0, 1, 1, -1};
  const std::vector<std::uint32_t> prims = {
      3, 9,       // both on object 0, as the reference: interior
      12, 5,      // one sample on object 0: a silhouette
      kMiss, 15,  // a miss: not interior
      1, 2};      // the reference saw nothing (or several objects) there
  EXPECT_EQ(interior_mask(reference, prims, 2, object_first),
            (std::vector<std::uint8_t>{1, 0, 0, 0}));
}

TEST(Sweep, MedianOfOddAndEvenCounts) {
  EXPECT_EQ(median({3, 1, 2}), 2);
  EXPECT_EQ(median({4, 1, 3, 2}), 2.5);
}

// The words users type (the scene format, the CLI, --stats, the sweep's CSV) name the values the
// docs/cli.md says they name: each spelled out here, not read back from the same table.
TEST(Names, EachWordNamesItsValue) {
  using V = std::vector<std::string>;
  EXPECT_EQ(names_of<Core>(), (V{"raycast", "scanline", "reference"}));
  EXPECT_EQ(names_of<ShadingMode>(), (V{"flat", "gouraud", "phong"}));
  EXPECT_EQ(names_of<SpecularModel>(), (V{"phong", "blinn"}));
  EXPECT_EQ(names_of<Interp>(), (V{"perspective", "screen"}));
  EXPECT_EQ(names_of<BvhQuality>(), (V{"auto", "low", "medium", "high"}));
  EXPECT_EQ(from_name<Core>("scanline"), Core::Scanline);
  EXPECT_EQ(from_name<Core>("reference"), Core::Reference);
  EXPECT_EQ(from_name<ShadingMode>("gouraud"), ShadingMode::Gouraud);
  EXPECT_EQ(from_name<ShadingMode>("flat"), ShadingMode::Flat);
  EXPECT_EQ(from_name<SpecularModel>("blinn"), SpecularModel::Blinn);
  EXPECT_EQ(from_name<Interp>("screen"), Interp::Screen);
  EXPECT_EQ(from_name<BvhQuality>("medium"), BvhQuality::Medium);
  EXPECT_STREQ(name_of(Ease::Smoothstep), "smoothstep");
  EXPECT_FALSE(from_name<ShadingMode>("Phong").has_value());  // names are exact
  EXPECT_FALSE(from_name<Core>("").has_value());
}

// The sweep's lists and sizes are refused before any work: an empty item says so (CLI11 took the
// next argument as the list: "Value -o not in range"), a run count over the cap, and a
// tessellation whose frame cannot fit (exit 3 with the breakdown, as render's) — at once,
// nothing written.
TEST(SweepCli, BadListsAndSizesAreRefusedBeforeAnyWork) {
  test::TempDir dir;
  const std::string scene = (test::source_dir() / "scenes/sphere.toml").string();
  const std::string out = (dir / "s").string();
  test::CliResult r = test::run_cli(fmt::format("sweep {} --tessellation ,,, -o {}", scene, out));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "shadelab: error: --tessellation: ',,,' has an empty item: give values "
                   "separated by commas (see shadelab --help)\n");
  r = test::run_cli(fmt::format("sweep {} --spp 1,,4 -o {}", scene, out));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--spp: '1,,4' has an empty item"), std::string::npos) << r.err;
  std::string many;
  for (int t = 2; t < 200; ++t) many += fmt::format("{}{}", t > 2 ? "," : "", t);
  r = test::run_cli(fmt::format("sweep {} --tessellation {} -o {}", scene, many, out));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, fmt::format("shadelab: error: the sweep's lists make {} runs (tessellations × "
                               "shadings × cores × spp × interpolations × shadow maps), more than the 1000 a "
                               "sweep may have\n",
                               198 * 3 * 2 * 2));
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ulimit -v and AddressSanitizer's shadow do not mix";
#endif
  r = test::run_cli(fmt::format("sweep {} --tessellation 4096 -o {}", scene, out),
                    "ulimit -v 3000000;");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.err.rfind("shadelab: error: this frame needs an estimated ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("of memory is available"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "s" / "sweep.csv"));
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// sweep -o follows render's rule: a missing folder is refused before any work, not made; the
// directory itself is made in a folder that exists.
TEST(SweepCli, AMissingOutputFolderIsRefused) {
  test::TempDir dir;
  const std::string scene = (test::source_dir() / "scenes/sphere.toml").string();
  const std::string deep = (dir / "nope" / "deeper").string();
  const test::CliResult r = test::run_cli(fmt::format("sweep {} -q -o {}", scene, deep));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, fmt::format("shadelab: error: -o {}: directory '{}' does not exist\n", deep,
                               (dir / "nope").string()));
  EXPECT_FALSE(std::filesystem::exists(dir / "nope"));
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The timing noise against the ranking, on constructed runs: the Pareto front's closest times
// are 10 ms and 11 ms (a 10 % gap); a run whose frames spread from 9 to 12 ms about a 10 ms
// median (30 %) makes the ranking noise, one of 9.9 to 10.2 ms (3 %) does not.
TEST(Sweep, TheTimingSpreadIsHeldAgainstTheGapsTheRankingDependsOn) {
  const auto run = [](double seconds, double rmse, double lo, double hi) {
    SweepRun r;
    r.seconds = seconds, r.seconds_min = lo, r.seconds_max = hi, r.all.rmse = rmse;
    return r;
  };
  std::vector<SweepRun> runs = {run(0.010, 0.5, 0.0099, 0.0102), run(0.011, 0.4, 0.011, 0.011),
                                run(0.020, 0.1, 0.020, 0.020), run(0.030, 0.9, 0.030, 0.030)};
  const SweepNoise quiet = sweep_noise(runs);
  EXPECT_NEAR(quiet.spread, 0.03, 1e-9);
  EXPECT_NEAR(quiet.gap, 0.1, 1e-9);  // 10 → 11 ms; the 30 ms run is off the front
  EXPECT_FALSE(quiet.noisy());
  runs[0] = run(0.010, 0.5, 0.009, 0.012);
  const SweepNoise noisy = sweep_noise(runs);
  EXPECT_NEAR(noisy.spread, 0.3, 1e-9);
  EXPECT_TRUE(noisy.noisy());
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The shadow-map axis: the scanline core's runs at each size, the ray-cast core's once; a
// sweep over it writes each run's size, and the map's error against the exact shadow falls as
// the map grows while the rays' is below every map's. A scene whose lights cast no shadows
// refuses the axis.
// Every column of sweep.csv and every key of sweep.json's runs held, by name, to its definition
// recomputed here from images rendered on their own: each run's image by `render` of the scene
// at its tessellation, the reference by `render --core reference`; RMSE over every channel,
// PSNR = 10·log10(1 / MSE), the largest per-pixel error (its largest channel difference) and
// the error at rank ⌊0.99 n⌋ of the n sorted, over all pixels and over the interior: at one
// sample a pixel, the pixels where both images see the plane (not the black background, which
// the lit plane never is), so that no two columns can hold the same figures unnoticed. The
// combination's columns, the plane's 2t² triangles, the times' order, the rank and the host are
// checked too.
TEST(SweepCli, EveryColumnIsItsDefinitionRecomputedFromTheImages) {
  test::TempDir dir;
  const auto scene = [&](int t) {
    return dir.write(fmt::format("plane{}.toml", t),
                     fmt::format("[camera]\neye = [0.0, 1.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\n"
                                 "up = [0.0, 0.0, -1.0]\nfov_y = 40\n"
                                 "[image]\nwidth = 48\nheight = 36\n"
                                 "[[lights]]\nposition = [0.3, 0.2, 0.1]\n"
                                 "[[objects]]\nshape = \"plane\"\nsize = 0.5\nsubdivisions = {}\n",
                                 t));
  };
  const std::string out = (dir / "sweep").string();
  const test::CliResult r = test::run_cli(fmt::format(
      "sweep {} -q --tessellation 2,8 --shading flat,gouraud --core raycast,scanline --spp 1 "
      "--repeat 2 --reference-spp 1 -o {}",
      scene(2).string(), out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto render = [&](const std::string& flags, const std::string& name, int t) {
    const std::string path = (dir / name).string();
    const test::CliResult rr =
        test::run_cli(fmt::format("render {} {} -q -o {}", scene(t).string(), flags, path));
    EXPECT_EQ(rr.exit_code, 0) << rr.err;
    return read_image(path);
  };
  const Image reference = render("--core reference --spp 1", "reference.exr", 2);
  struct Figures {
    double rmse, psnr, max, p99;
  };
  const auto figures = [&](const Image& im, bool interior) {
    double sum = 0;
    std::vector<double> errors;
    for (std::size_t i = 0; i < im.pixels.size(); ++i) {
      if (interior && (im.pixels[i] == glm::vec3(0.f) || reference.pixels[i] == glm::vec3(0.f)))
        continue;
      double e = 0;
      for (int c = 0; c < 3; ++c) {
        const double d = double(im.pixels[i][c]) - double(reference.pixels[i][c]);
        sum += d * d, e = std::max(e, std::abs(d));
      }
      errors.push_back(e);
    }
    const double mse = sum / (3.0 * double(errors.size()));
    std::sort(errors.begin(), errors.end());
    return Figures{std::sqrt(mse), 10.0 * std::log10(1.0 / mse), errors.back(),
                   errors[std::size_t(0.99 * double(errors.size()))]};
  };

  // The CSV by its header's names.
  std::istringstream csv(test::read_bytes(dir / "sweep" / "sweep.csv"));
  std::string line;
  std::getline(csv, line);
  const auto split = [](const std::string& text) {
    std::vector<std::string> parts;
    std::stringstream ss(text);
    for (std::string part; std::getline(ss, part, ',');) parts.push_back(part);
    return parts;
  };
  const std::vector<std::string> header = split(line);
  const nlohmann::json j = nlohmann::json::parse(test::read_bytes(dir / "sweep" / "sweep.json"));
  char host[256] = {};
  ASSERT_EQ(::gethostname(host, sizeof host - 1), 0);
  std::size_t rows = 0;
  for (; std::getline(csv, line); ++rows) {
    const std::vector<std::string> cells = split(line);
    ASSERT_EQ(cells.size(), header.size()) << line;
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size(); ++k) row[header[k]] = cells[k];
    ASSERT_LT(rows, j["runs"].size());
    const nlohmann::json& run = j["runs"][rows];
    SCOPED_TRACE(line);
    const int t = std::stoi(row.at("tessellation"));
    const Image im = render(fmt::format("--core {} --shading {} --spp {} --interp {}", row.at("core"),
                                        row.at("shading"), row.at("spp"), row.at("interp")),
                            fmt::format("run{}.exr", rows), t);
    const Figures all = figures(im, false), inner = figures(im, true);
    ASSERT_GT(all.max, 1e-3);  // the plane's shading is not exact at these tessellations
    ASSERT_GT(inner.rmse, all.rmse * 1.2);  // the background's pixels agree: all is lower
    for (const char* suffix : {"", "_interior"}) {
      const std::string s = suffix;
      const Figures& f = s.empty() ? all : inner;
      // The CSV prints 9 significant digits (PSNR 4 decimals); the JSON the doubles.
      EXPECT_NEAR(std::stod(row.at("rmse" + s)), f.rmse, 1e-8 * f.rmse + 1e-12) << s;
      EXPECT_NEAR(std::stod(row.at("psnr" + s)), f.psnr, 1e-4) << s;
      EXPECT_NEAR(std::stod(row.at("max" + s)), f.max, 1e-8 * f.max) << s;
      EXPECT_NEAR(std::stod(row.at("p99" + s)), f.p99, 1e-8 * f.p99) << s;
      EXPECT_NEAR(run.at("rmse" + s).get<double>(), f.rmse, 1e-12) << s;
      const nlohmann::json& e = run.at(s.empty() ? "all" : "interior");  // its four figures
      EXPECT_NEAR(e.at("rmse").get<double>(), f.rmse, 1e-12) << s;
      EXPECT_NEAR(e.at("psnr").get<double>(), f.psnr, 1e-9) << s;
      EXPECT_NEAR(e.at("max").get<double>(), f.max, 1e-7) << s;  // a float's error
      EXPECT_NEAR(e.at("p99").get<double>(), f.p99, 1e-7) << s;
    }
    EXPECT_EQ(std::stoi(row.at("triangles")), 2 * t * t);
    EXPECT_EQ(run.at("triangles").get<int>(), 2 * t * t);
    for (const char* key : {"tessellation", "spp", "shadow_map", "rank"})
      EXPECT_EQ(std::stoi(row.at(key)), run.at(key).get<int>()) << key;
    for (const char* key : {"shading", "core", "interp", "host"})
      EXPECT_EQ(row.at(key), run.at(key).get<std::string>()) << key;
    EXPECT_EQ(row.at("shadow_map"), "0");
    EXPECT_EQ(row.at("rank"), "0");
    EXPECT_EQ(row.at("host"), std::string(host));
    const double lo = std::stod(row.at("seconds_min")), mid = std::stod(row.at("seconds")),
                 hi = std::stod(row.at("seconds_max"));
    EXPECT_TRUE(0 < lo && lo <= mid && mid <= hi) << lo << " " << mid << " " << hi;
    EXPECT_NEAR(run.at("seconds").get<double>(), mid, 5e-7);
    EXPECT_NEAR(run.at("seconds_min").get<double>(), lo, 5e-7);
    EXPECT_NEAR(run.at("seconds_max").get<double>(), hi, 5e-7);
  }
  EXPECT_EQ(rows, 2u * 2u * 2u);  // t × mode × core
  EXPECT_EQ(rows, j["runs"].size());
}

TEST(SweepCli, ShadowMapsAreAnAxisMeasuredAgainstTheExactShadow) {
  const auto combos = sweep_combinations({8}, {ShadingMode::Phong}, {Core::Raycast, Core::Scanline},
                                         {Interp::Perspective}, {1}, {256, 4096});
  ASSERT_EQ(combos.size(), 3u);
  EXPECT_EQ(combos[0].core, Core::Raycast);
  EXPECT_EQ(combos[0].shadow_map, 0);
  EXPECT_EQ(combos[1].shadow_map, 256);
  EXPECT_EQ(combos[2].shadow_map, 4096);

  test::TempDir dir;
  const std::string scene_text =
      "[camera]\neye = [0.0, 3.5, 6.0]\nlook_at = [0.0, 0.6, 0.0]\n"
      "[image]\nwidth = 160\nheight = 90\n"
      "[[lights]]\nposition = [-6.0, 14.0, 4.5]\nshadows = true\n"
      "[[objects]]\nshape = \"sphere\"\ntranslate = [0.0, 1.25, 0.0]\n"
      "[[objects]]\nshape = \"plane\"\nsize = 12.0\n";
  const auto scene = dir.write("s.toml", scene_text);
  const std::string out = (dir / "sweep").string();
  const test::CliResult r = test::run_cli(
      fmt::format("sweep {} -q --tessellation 64 --shading phong --spp 1 --repeat 1 "
                  "--shadow-map 64,256,1024 -o {}",
                  scene.string(), out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::read_bytes(dir / "sweep" / "sweep.json"));
  std::map<int, double> map_rmse;
  double ray_rmse = -1;
  for (const auto& run : j["runs"]) {
    if (run["core"] == "raycast") {
      EXPECT_EQ(run["shadow_map"], 0);
      ray_rmse = run["rmse"];
    } else {
      map_rmse[run["shadow_map"].get<int>()] = run["rmse"];
    }
  }
  ASSERT_EQ(map_rmse.size(), 3u);
  EXPECT_GT(map_rmse[64], map_rmse[256]);
  EXPECT_GT(map_rmse[256], map_rmse[1024]);
  EXPECT_GT(ray_rmse, 0.0);
  EXPECT_LT(ray_rmse, map_rmse[1024]);
  EXPECT_NE(test::read_bytes(dir / "sweep" / "sweep.csv").find(",shadow_map,"), std::string::npos);

  const auto dark = dir.write("d.toml", "[[lights]]\n[[objects]]\nshape = \"sphere\"\n");
  const test::CliResult refused = test::run_cli(
      fmt::format("sweep {} --shadow-map 256 -o {}", dark.string(), (dir / "d").string()));
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_EQ(refused.err, fmt::format("shadelab: error: {}: --shadow-map: no light of the scene "
                                     "casts shadows (a light with shadows = true)\n",
                                     dark.string()));
}

}  // namespace
}  // namespace shadelab
