// The command line as a user meets it: every bad input gets exit 2, one line saying where, and
// no output file; a good render writes its image and its stats.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shadelab/image.h"
#include "util.h"

namespace shadelab {
namespace {

struct BadInput {
  const char* what;
  std::string scene;     // scene.toml text
  std::string expected;  // a part of the message, after "shadelab: error: "
  std::string mesh_name = "", mesh_text = "";
};

void PrintTo(const BadInput& b, std::ostream* os) {
  *os << b.what;
}

class CliBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, ExitsTwoWithOneLineAndNoOutput) {
  const BadInput& c = GetParam();
  test::TempDir dir;
  const auto scene = dir.write("scene.toml", c.scene);
  if (!c.mesh_name.empty()) dir.write(c.mesh_name, c.mesh_text);
  const auto out = dir / "out.png";
  const test::CliResult r =
      test::run_cli(fmt::format("render {} -o {} --quiet", scene.string(), out.string()));
  EXPECT_EQ(r.exit_code, 2) << c.what << ": " << r.err;
  EXPECT_EQ(r.err.rfind("shadelab: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.what << ": " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_TRUE(r.out.empty());
}

const char* kMeshScene = "[[objects]]\nmesh = \"m.off\"\n";

INSTANTIATE_TEST_SUITE_P(
    Cli, CliBadInput,
    ::testing::Values(
        BadInput{"malformed TOML", "[camera\n", "scene.toml:1:8: "},
        BadInput{"unknown key", "[[lights]]\n[[lights]]\nintensty = [1, 1, 1]\n",
                 "scene.toml:3:1: lights[1]: unknown key 'intensty' (did you mean 'intensity'?)"},
        BadInput{"negative intensity", "[[lights]]\nintensity = [1, -2, 1]\n",
                 "scene.toml:2:13: lights[0].intensity must be ≥ 0"},
        BadInput{"ns < 0", "[materials.m]\nns = -3\n",
                 "scene.toml:2:6: materials.m.ns must be ≥ 0"},
        BadInput{"fov_y", "[camera]\nfov_y = 200\n",
                 "scene.toml:2:9: camera: fov_y must lie in (0, 180)"},
        BadInput{"zero up", "[camera]\nup = [0, 0, 0]\n",
                 "scene.toml:2:6: camera: up must not be zero"},
        BadInput{"parallel up", "[camera]\nup = [0, -1, -5]\n",
                 "scene.toml:2:6: camera: up must not be parallel"},
        BadInput{"eye == look_at", "[camera]\neye = [1, 1, 1]\nlook_at = [1, 1, 1]\n",
                 "scene.toml:3:11: camera: eye and look_at must differ"},
        BadInput{"width", "[image]\nwidth = 16385\n",
                 "scene.toml:2:9: image.width must be an integer from 1 to 16384"},
        BadInput{"spp not square", "[render]\nspp = 8\n", "render.spp must be a perfect square"},
        BadInput{"spp over 256", "[render]\nspp = 289\n",
                 "render.spp must be an integer from 1 to 256"},
        BadInput{"missing mesh", "[[objects]]\nmesh = \"nope.off\"\n", "objects[0].mesh: "},
        BadInput{"empty mesh", kMeshScene, "m.off: empty file", "m.off", ""},
        BadInput{"unsupported mesh", "[[objects]]\nmesh = \"m.xyz\"\n",
                 "unsupported mesh format '.xyz'", "m.xyz", "x"},
        BadInput{"mesh without triangles", kMeshScene, "m.off: no triangles", "m.off",
                 "OFF\n1 0 0\n0 0 0\n"},
        BadInput{"index out of range", kMeshScene, "m.off:6: face 0: index 3 out of range", "m.off",
                 "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"},
        BadInput{"NaN coordinate", kMeshScene, "m.off:3: vertex 0: coordinate is not finite",
                 "m.off", "OFF\n3 1 0\nnan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
        BadInput{"header larger than file", kMeshScene,
                 "m.off:2: header declares 4000000000 vertices", "m.off",
                 "OFF\n4000000000 4000000000 0\n"},
        BadInput{"unknown material",
                 "[materials.clay]\n[[objects]]\nshape = \"cube\"\nmaterial = \"clay2\"\n",
                 "scene.toml:4:12: objects[0].material names an unknown material 'clay2' (did you "
                 "mean 'clay'?)"}),
    [](const ::testing::TestParamInfo<BadInput>& info) {
      return test::param_name(info.param.what);
    });

TEST(Cli, UnreadableMeshIsADirectory) {
  test::TempDir dir;
  std::filesystem::create_directory(dir / "m.off");
  const auto scene = dir.write("scene.toml", kMeshScene);
  const test::CliResult r = test::run_cli("info " + scene.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("m.off: is a directory"), std::string::npos) << r.err;
}

TEST(Cli, BadFlagsAreUsageErrors) {
  test::TempDir dir;
  for (const char* flags : {"--spp 3", "--spp 512", "--width 0", "--height 20000",
                            "--shading glossy", "--core gpu", "--no-such-flag", "-o "}) {
    const test::CliResult r =
        test::run_cli(fmt::format("render {} -o {}/x.png", flags, dir.path().string()));
    EXPECT_EQ(r.exit_code, 2) << flags;
    EXPECT_EQ(r.err.rfind("shadelab: error: ", 0), 0u) << flags << ": " << r.err;
  }
  EXPECT_EQ(test::run_cli("").exit_code, 2);
  EXPECT_EQ(test::run_cli(fmt::format("render -o {}/x.bogus", dir.path().string())).exit_code, 2);
  EXPECT_EQ(test::run_cli(fmt::format("render -o {}/nodir/x.png", dir.path().string())).exit_code,
            2);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(Cli, HelpIsTrueAndExitsZero) {
  const test::CliResult r = test::run_cli("render --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag : {"--core", "--shading", "--specular", "--width", "--height", "--spp",
                           "--threads", "--quiet", "--stats", "-o"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  EXPECT_EQ(test::run_cli("--help").exit_code, 0);
  // sweep's lists give examples of their own values, each line its flag's.
  const test::CliResult sweep = test::run_cli("sweep --help");
  EXPECT_EQ(sweep.exit_code, 0);
  for (const char* line : {"--shading TEXT:NAME ...     Shading modes: flat, gouraud, phong (default "
                           "all three) (a list, e.g. flat,phong: commas or spaces between)",
                           "--core TEXT:NAME ...        Cores: raycast, scanline (default both) (a "
                           "list, e.g. raycast,scanline: commas or spaces between)"})
    EXPECT_NE(sweep.out.find(line), std::string::npos) << line << "\n" << sweep.out;
}

TEST(Cli, FailedRenderLeavesExistingOutputUntouched) {
  test::TempDir dir;
  const auto out = dir.write("keep.png", "an earlier image");
  const auto scene = dir.write("scene.toml", "[camera]\nfov_y = -1\n");
  EXPECT_EQ(
      test::run_cli(fmt::format("render {} -o {} -q", scene.string(), out.string())).exit_code, 2);
  EXPECT_EQ(test::read_bytes(out), "an earlier image");
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir.path())) ++files, (void)e;
  EXPECT_EQ(files, 2);
}

TEST(Cli, RenderWritesImageAndStats) {
  test::TempDir dir;
  const auto out = dir / "t.png", stats = dir / "s.json";
  const test::CliResult r = test::run_cli(fmt::format(
      "render {} -o {} --width 64 --height 48 --shading gouraud --spp 4 --threads 2 --stats {}",
      (test::source_dir() / "scenes/teapot.toml").string(), out.string(), stats.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image im = read_image(out.string());
  EXPECT_EQ(im.width, 64);
  EXPECT_EQ(im.height, 48);
  EXPECT_NE(r.out.find("wrote "), std::string::npos);
  // The stats parsed, their counts against the scene's own: the teapot's patches and the plane,
  // less the degenerate triangles of the patches' collapsed rows.
  const nlohmann::json st = nlohmann::json::parse(test::read_bytes(stats));
  const SceneFile scene = load_scene(test::source_dir() / "scenes/teapot.toml");
  EXPECT_EQ(st["core"], "raycast");
  EXPECT_EQ(st["shading"], "gouraud");
  EXPECT_EQ(st["specular"], "phong");
  EXPECT_EQ(st["width"], 64);
  EXPECT_EQ(st["height"], 48);
  EXPECT_EQ(st["spp"], 4);
  EXPECT_EQ(st["threads"], 2);
  EXPECT_EQ(st["triangles"].get<std::size_t>(), scene.scene.triangle_count());
  EXPECT_EQ(st["objects"].get<std::size_t>(), scene.scene.objects.size());
  EXPECT_EQ(st["lights"].get<std::size_t>(), scene.scene.lights.size());
  EXPECT_EQ(st["frames"], 1);
  EXPECT_TRUE(st["scene"].is_string());
  for (const char* key : {"load", "prepare", "build", "setup", "render", "write", "total"})
    EXPECT_GE(st["seconds"][key].get<double>(), 0.0) << key;
  EXPECT_GT(st["samples_per_second"].get<double>(), 0.0);
  const test::CliResult quiet =
      test::run_cli(fmt::format("render -q -o {} --width 8 --height 8", out.string()));
  EXPECT_EQ(quiet.exit_code, 0);
  EXPECT_TRUE(quiet.out.empty() && quiet.err.empty());
}

TEST(Cli, RepeatRendersFramesAndReportsMedianMinimumAndFirst) {
  test::TempDir dir;
  const auto one = dir / "one.png", many = dir / "many.png", stats = dir / "s.json";
  ASSERT_EQ(
      test::run_cli(fmt::format("render -q --width 64 --height 48 -o {}", one.string())).exit_code,
      0);
  const test::CliResult r = test::run_cli(fmt::format(
      "render --width 64 --height 48 --repeat 4 -o {} --stats {}", many.string(), stats.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::read_bytes(one), test::read_bytes(many));  // every frame is the same image
  const nlohmann::json st = nlohmann::json::parse(test::read_bytes(stats));
  EXPECT_EQ(st["frames"], 4);
  const nlohmann::json& sec = st["seconds"];
  const double median = sec["render"], min = sec["render_min"], first = sec["render_first"],
               setup = sec["setup"];
  EXPECT_GT(min, 0.0);
  EXPECT_LE(min, median);  // over frames 2–4
  EXPECT_GT(first, 0.0);
  EXPECT_GE(setup, 0.0);
  EXPECT_NE(r.out.find("  frames  4: median "), std::string::npos) << r.out;
  const test::CliResult bad = test::run_cli("render -q --repeat 0");
  EXPECT_EQ(bad.exit_code, 2);
}

// info's counts and bounds against the file, by a second path: an OFF of 40 vertices at known
// (pseudo-random) places and 38 fan triangles, read here by a few lines of its own — the
// triangles, the vertices and the box, as info prints them (4 significant digits), and the
// total; a model's camera looks at the box's centre.
TEST(Cli, InfoCountsAndBoundsAreTheFilesOwn) {
  test::TempDir dir;
  std::string off = "OFF\n40 38 0\n";
  glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  unsigned state = 12345;
  const auto next = [&] { return (state = state * 1103515245u + 12345u) % 20000 / 1000.0 - 7.3; };
  for (int i = 0; i < 40; ++i) {
    const glm::dvec3 v(next(), next() * 0.5, next() + 3.0);
    off += fmt::format("{} {} {}\n", v.x, v.y, v.z);
    const glm::dvec3 held = glm::dvec3(glm::vec3(v));  // a mesh holds floats
    lo = glm::min(lo, held), hi = glm::max(hi, held);
  }
  for (int i = 1; i + 1 < 40; ++i) off += fmt::format("3 0 {} {}\n", i, i + 1);
  const std::string path = dir.write("fan.off", off).string();
  const test::CliResult r = test::run_cli("info " + path);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string want = fmt::format(
      "  objects[0] (fan.off): 38 triangles, 40 vertices, bounds ({:.4g}, {:.4g}, {:.4g}) – "
      "({:.4g}, {:.4g}, {:.4g}); ",
      lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
  EXPECT_NE(r.out.find(want), std::string::npos) << want << "\n" << r.out;
  EXPECT_NE(r.out.find("\ntriangles  38\n"), std::string::npos) << r.out;
  const glm::dvec3 centre = 0.5 * (lo + hi);
  EXPECT_NE(r.out.find(fmt::format("→ look_at ({:.6g}, {:.6g}, {:.6g})", centre.x, centre.y, centre.z)),
            std::string::npos)
      << r.out;
}

TEST(Cli, InfoReportsDegenerateFaces) {
  test::TempDir dir;
  dir.write("m.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n2 0 0\n3 0 1 2\n3 0 1 3\n");
  const auto scene = dir.write("scene.toml", kMeshScene);
  const test::CliResult r = test::run_cli("info " + scene.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 degenerate (zero-area) triangles skipped"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("triangles  1"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

TEST(CliCompare, PassingReportWithTimesJsonAndHeatMap) {
  test::TempDir dir;
  const auto diff = dir / "diff.png", stats = dir / "c.json";
  const test::CliResult r = test::run_cli(fmt::format(
      "compare {} --shading phong --width 320 --height 180 -o {} --stats {}",
      (test::source_dir() / "scenes/teapot.toml").string(), diff.string(), stats.string()));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  for (const char* part :
       {"raycast", "scanline", "RMSE", "PSNR", "max", "agree", "PASS", "scanline/raycast = "})
    EXPECT_NE(r.out.find(part), std::string::npos) << part << " in " << r.out;
  EXPECT_EQ(read_image(diff.string()).width, 320);
  const nlohmann::json c = nlohmann::json::parse(test::read_bytes(stats));
  for (const char* key : {"rmse", "psnr", "max_error", "over_fraction", "visibility_agreement",
                          "threshold"})
    EXPECT_TRUE(c[key].is_number()) << key;
  EXPECT_EQ(c["max_at"].size(), 2u);
  EXPECT_EQ(c["over_threshold"], 0);
  EXPECT_EQ(c["pass"], true);  // exit 0: the comparison passed
  EXPECT_DOUBLE_EQ(c["threshold"].get<double>(), 1.0 / 255.0);
  EXPECT_EQ(c["a"]["core"], "raycast");
  EXPECT_EQ(c["b"]["core"], "scanline");
}

TEST(CliCompare, ExitsOneWhenTooManyPixelsDiffer) {
  // Perspective-correct against screen-space interpolation on a plane seen at a grazing angle.
  test::TempDir dir;
  const auto scene = dir.write("graze.toml", R"(
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
[image]
width = 200
height = 150
[render]
shading = "gouraud"
[[lights]]
position = [-3.5, 0.6, 3.5]
attenuation = [0.2, 0, 0.5]
[[objects]]
shape = "plane"
size = 8
rotate = [15, 0, 0]
)");
  const test::CliResult same = test::run_cli(fmt::format("compare {} -q", scene.string()));
  EXPECT_EQ(same.exit_code, 0) << same.err;
  const test::CliResult off =
      test::run_cli(fmt::format("compare {} --interp screen", scene.string()));
  EXPECT_EQ(off.exit_code, 1) << off.out << off.err;
  EXPECT_NE(off.out.find("FAIL"), std::string::npos);
  // Everything allowed: passes again.
  EXPECT_EQ(
      test::run_cli(fmt::format("compare {} --interp screen -q --failpercent 100", scene.string()))
          .exit_code,
      0);
  // Bad input is still 2.
  EXPECT_EQ(test::run_cli(fmt::format("compare {} --b gpu", scene.string())).exit_code, 2);
  EXPECT_EQ(test::run_cli(fmt::format("compare {} --fail -1", scene.string())).exit_code, 2);
}

TEST(CliRender, ScanlineCoreRenders) {
  test::TempDir dir;
  const auto out = dir / "s.exr";
  const test::CliResult r = test::run_cli(
      fmt::format("render --core scanline --width 64 --height 36 -q -o {}", out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_image(out.string()).height, 36);
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

TEST(CliSweep, WritesCsvJsonAndPlots) {
  test::TempDir dir;
  const auto out = dir / "report";
  const test::CliResult r = test::run_cli(
      fmt::format("sweep {} --width 64 --height 36 --tessellation 4,8 --shading flat,phong --spp 1 "
                  "--interp perspective,screen "
                  "--reference-spp 16 --repeat 1 -o {}",
                  (test::source_dir() / "scenes/sphere.toml").string(), out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // 2 tessellations × 2 modes × (ray-cast + scanline perspective + scanline screen) × 1 spp
  const std::string csv = test::read_bytes(out / "sweep.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 2 * 2 * 3);
  const std::string json = test::read_bytes(out / "sweep.json");
  for (const char* key : {"\"reference\"", "\"orders\"", "\"equal_time_winners\"", "\"pareto\"",
                          "\"runs\"", "\"rmse_interior\"", "\"p99\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  EXPECT_TRUE(std::filesystem::exists(out / "reference.png"));
  if (std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") == 0) {
    EXPECT_TRUE(std::filesystem::exists(out / "error_vs_time.png"));
    EXPECT_TRUE(std::filesystem::exists(out / "convergence.png"));
  }
  // Finer tessellation is closer to the true sphere, in the same run: a positive fitted order
  // of convergence (error ∝ t^−order) for each shading mode.
  const nlohmann::json report = nlohmann::json::parse(json);
  for (const char* mode : {"flat", "phong"}) {
    ASSERT_TRUE(report["orders"].contains(mode)) << mode;
    EXPECT_GT(report["orders"][mode].get<double>(), 0.5) << mode;
  }
}

// The plot script runs with an argument vector, not through a shell: an output directory
// named with a quote and a command substitution is a name, nothing more.
TEST(CliSweep, AnOutputNameIsNeverRunAsACommand) {
  test::TempDir dir;
  const auto out = dir / "it's $(touch pwned)";
  std::string quoted = "'";
  for (char c : out.string()) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  const test::CliResult r = test::run_cli(fmt::format(
      "sweep {} --width 32 --height 18 --tessellation 4 --shading flat --spp 1 --interp "
      "perspective --reference-spp 4 --repeat 1 -q -o {}",
      (test::source_dir() / "scenes/sphere.toml").string(), quoted));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(std::filesystem::exists(out / "sweep.json"));
  if (std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") == 0) {
    EXPECT_TRUE(std::filesystem::exists(out / "convergence.png"));
  }
  EXPECT_FALSE(std::filesystem::exists("pwned"));
  EXPECT_FALSE(std::filesystem::exists(dir / "pwned"));
}

TEST(CliSweep, RefusesScenesWithoutTrueSurfaces) {
  test::TempDir dir;
  const test::CliResult r = test::run_cli(
      fmt::format("sweep {} --width 32 --height 18 -q -o {}",
                  (test::source_dir() / "scenes/bunny.toml").string(), (dir / "x").string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("the reference core renders only shapes with a true surface"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// OpenImageIO lives in the image module, loaded on first use: the program does not link it, a
// command that writes no image (or a PNG, or an EXR) runs without the module, and one that needs
// it says why it cannot.
TEST(Cli, TheImageModuleIsLoadedOnlyToReadOrWriteImages) {
  std::string needed;
  {
    FILE* pipe = ::popen(fmt::format("readelf -d {}", test::shadelab_exe()).c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) needed.append(buffer, n);
    ::pclose(pipe);
  }
  EXPECT_NE(needed.find("NEEDED"), std::string::npos) << "readelf printed nothing";
  EXPECT_EQ(needed.find("OpenImageIO"), std::string::npos) << needed;

  test::TempDir dir;
  const auto scene = dir.write("scene.toml", "[image]\nwidth = 32\nheight = 24\n");
  const std::string missing = "SHADELAB_IMAGEIO=/nonexistent/libshadelab-imageio.so";
  EXPECT_EQ(test::run_cli("--help", missing).exit_code, 0);
  const test::CliResult info = test::run_cli("info " + scene.string(), missing);
  EXPECT_EQ(info.exit_code, 0) << info.err;
  // PNG is shadelab's own writer (png.h) and EXR the EXR module's (OpenEXR); every other
  // format needs the image module.
  for (const char* ext : {"png", "exr"}) {
    const auto image = dir / fmt::format("out.{}", ext);
    const test::CliResult p =
        test::run_cli(fmt::format("render {} -q -o {}", scene.string(), image.string()), missing);
    EXPECT_EQ(p.exit_code, 0) << p.err;
    EXPECT_TRUE(std::filesystem::exists(image)) << ext;
  }
  // A module that cannot be loaded is named, and nothing is written: the image module for a
  // TIFF, the EXR module for an EXR.
  struct Lost {
    const char *file, *variable, *module;
  };
  for (const Lost& m : {Lost{"out.tif", "SHADELAB_IMAGEIO", "libshadelab-imageio.so"},
                        Lost{"lost.exr", "SHADELAB_EXR", "libshadelab-exr.so"}}) {
    const auto out = dir / m.file;
    const std::string lost = fmt::format("/nonexistent/{}", m.module);
    const test::CliResult r =
        test::run_cli(fmt::format("render {} -q -o {}", scene.string(), out.string()),
                      fmt::format("{}={}", m.variable, lost));
    EXPECT_EQ(r.exit_code, 3);
    EXPECT_EQ(r.err, fmt::format("shadelab: error: {0}: cannot be loaded: {0}: cannot open shared "
                                 "object file: No such file or directory\n",
                                 lost));
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// --png-compression trades size for time and nothing else: level 0 stores, 9 compresses most,
// and both decode to the same pixels; a level outside 0–9 is a usage error.
TEST(Cli, PngCompressionChangesTheSizeNotThePixels) {
  test::TempDir dir;
  const auto scene = dir.write("scene.toml", "[image]\nwidth = 96\nheight = 64\n");
  const auto stored = dir / "stored.png", smallest = dir / "smallest.png";
  for (const auto& [level, out] : {std::pair{0, stored}, std::pair{9, smallest}}) {
    const test::CliResult r = test::run_cli(fmt::format(
        "render {} -q --png-compression {} -o {}", scene.string(), level, out.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // Stored: at least the 3 bytes of each of the 96·64 pixels, and a filter byte a row.
  EXPECT_GE(std::filesystem::file_size(stored), 96u * 64u * 3u + 64u);
  EXPECT_LT(std::filesystem::file_size(smallest), std::filesystem::file_size(stored) / 2);
  const Image a = read_image(stored.string()), b = read_image(smallest.string());
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  for (std::size_t i = 0; i < a.pixels.size(); ++i) ASSERT_EQ(a.pixels[i], b.pixels[i]) << i;
  const test::CliResult bad = test::run_cli(
      fmt::format("render {} -q --png-compression 10 -o {}", scene.string(), (dir / "x.png").string()));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The BVH's build quality changes how Embree finds the nearest triangle, not which it is: every
// quality renders the same image (as pixels), and an unknown one is a usage error.
TEST(Cli, EveryBvhQualityRendersTheSameImage) {
  test::TempDir dir;
  const std::string scene = (test::source_dir() / "scenes/teapot.toml").string();
  std::vector<Image> images;
  for (const char* q : {"auto", "low", "medium", "high"}) {
    const auto out = dir / fmt::format("{}.exr", q);
    const test::CliResult r = test::run_cli(fmt::format(
        "render {} -q --width 160 --height 120 --bvh-quality {} -o {}", scene, q, out.string()));
    ASSERT_EQ(r.exit_code, 0) << q << ": " << r.err;
    images.push_back(read_image(out.string()));
  }
  for (std::size_t i = 1; i < images.size(); ++i)
    EXPECT_TRUE(images[i].pixels == images[0].pixels) << i;
  EXPECT_EQ(test::run_cli(fmt::format("render {} -q --bvh-quality best -o {}", scene,
                                      (dir / "x.png").string()))
                .exit_code,
            2);
  const auto bad = dir.write("bad.toml", "[render]\nbvh_quality = \"best\"\n");
  const test::CliResult r = test::run_cli(fmt::format("render {} -q -o {}", bad.string(),
                                                      (dir / "x.png").string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "shadelab: error: " + bad.string() +
                       ":2:15: render.bvh_quality must be one of 'auto', 'low', 'medium' or "
                       "'high', not 'best'\n");
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The usage lines name the program `shadelab` however it was started (here by its build path),
// and the top-level help lists every exit code.
TEST(Cli, HelpNamesTheProgramAndEveryExitCode) {
  const test::CliResult top = test::run_cli("--help");
  ASSERT_EQ(top.exit_code, 0);
  EXPECT_NE(top.out.find("Usage: shadelab [OPTIONS] SUBCOMMAND"), std::string::npos) << top.out;
  for (const char* code : {"0 done", "1 compare", "2 invalid input", "3 failure", "128 + N"})
    EXPECT_NE(top.out.find(code), std::string::npos) << code;
  const test::CliResult render = test::run_cli("render --help");
  EXPECT_NE(render.out.find("Usage: shadelab render"), std::string::npos) << render.out;
  EXPECT_EQ(render.out.find(test::shadelab_exe()), std::string::npos);
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The rough edges a new user meets first: --version, a misspelt subcommand or flag answered
// with the nearest one, one frame said in the singular, and a still's --frames explained.
TEST(Cli, VersionSuggestionsAndSingularFrames) {
  const test::CliResult v = test::run_cli("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.out.rfind("shadelab 0.1.0", 0), 0u) << v.out;
  const test::CliResult sub = test::run_cli("rendr");
  EXPECT_EQ(sub.exit_code, 2);
  EXPECT_EQ(sub.err,
            "shadelab: error: unknown subcommand 'rendr' (did you mean 'render'?); the "
            "subcommands are 'render', 'compare', 'sweep' or 'info' (see shadelab --help)\n");
  const test::CliResult flag = test::run_cli("render --thread 1");
  EXPECT_EQ(flag.exit_code, 2);
  EXPECT_EQ(flag.err,
            "shadelab: error: render: unknown flag '--thread' (did you mean '--threads'?) (see "
            "shadelab --help)\n");
  const test::CliResult value = test::run_cli("compare --failpercent=5 --shadng flat");
  EXPECT_EQ(value.err,
            "shadelab: error: compare: unknown flag '--shadng' (did you mean '--shading'?) (see "
            "shadelab --help)\n");
  test::TempDir dir;
  const test::CliResult one = test::run_cli(
      fmt::format("render --frames 0 --width 32 --height 18 -o {}", (dir / "f.png").string()));
  EXPECT_EQ(one.exit_code, 0) << one.err;
  EXPECT_EQ(one.out.rfind("wrote 1 frame, ", 0), 0u) << one.out;
  const test::CliResult still = test::run_cli(
      fmt::format("render --frames 0:3 -o {}", (dir / "f_%d.png").string()));
  EXPECT_EQ(still.exit_code, 2);
  EXPECT_EQ(still.err,
            "shadelab: error: --frames 0:3: the scene is a still: its one frame is 0 (an "
            "animation has [animation] frames = N)\n");
}

// The messages of a value a flag refuses, each the exact line: the nearest name for a value
// that is not one, a size given whole, a flag given twice, a background that is not three sRGB
// numbers, a model format shadelab does not read; and bare `shadelab`, the usage.
TEST(Cli, ARefusedValueSaysWhatTheFlagWants) {
  test::TempDir dir;
  const std::string out = (dir / "x.png").string();
  const std::string off = dir.write("tri.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").string();
  const std::string fbx = dir.write("tri.fbx", "; FBX 7.4.0 project file\n").string();
  const std::pair<std::string, std::string> cases[] = {
      {"render --shading phongg",
       "--shading: must be one of 'flat', 'gouraud' or 'phong', not 'phongg' (did you mean "
       "'phong'?) (see shadelab --help)"},
      {"render --shading Phong",
       "--shading: must be one of 'flat', 'gouraud' or 'phong', not 'Phong' (did you mean "
       "'phong'?) (see shadelab --help)"},
      {"render --core scanlin",
       "--core: must be one of 'raycast', 'scanline' or 'reference', not 'scanlin' (did you mean "
       "'scanline'?) (see shadelab --help)"},
      {"render " + off + " --up z",
       "--up: must be one of '+y', '-y', '+z', '-z', '+x' or '-x', not 'z' (did you mean '+z'?) "
       "(see shadelab --help)"},
      {"render --width 800x600",
       "--width: one side in pixels, not '800x600': give the size as --width 800 --height 600 "
       "(see shadelab --help)"},
      {"render --width 800 --width 600",
       "render: --width is given 2 times; give it once (see shadelab --help)"},
      {"render --background 1,1 " + off,
       "--background: three numbers R,G,B from 0 to 1 (sRGB), not '1,1' (see shadelab --help)"},
      {"render --background 2,0.5,0.5",
       "--background: R, G and B are sRGB, each a number from 0 to 1, not '2,0.5,0.5' (see "
       "shadelab --help)"},
      {"compare --diff-scale lg",
       "--diff-scale: the error shown white (a number), log or log:E, not 'lg' (did you mean "
       "'log'?) (see shadelab --help)"},
      {"compare --diff-scale log:0",
       "--diff-scale: must be a finite number ≥ 1e-12, not 'log:0' (see shadelab --help)"},
      {"render " + fbx,
       fbx + ": '.fbx' is not a format shadelab reads: a scene (.toml) or a model (.obj .ply "
             ".stl .off .gltf .glb)"},
  };
  for (const auto& [args, line] : cases) {
    const test::CliResult r = test::run_cli(fmt::format("{} -o {}", args, out));
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(r.err, "shadelab: error: " + line + "\n") << args;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  const test::CliResult bare = test::run_cli("");
  EXPECT_EQ(bare.exit_code, 2);
  EXPECT_EQ(bare.err.rfind("shadelab: still images", 0), 0u) << bare.err;
  EXPECT_NE(bare.err.find("Usage: shadelab [OPTIONS] SUBCOMMAND"), std::string::npos) << bare.err;
}

// An sRGB --background is the linear colour that encodes to it: 0.5 is linear 0.214.
TEST(Cli, TheBackgroundFlagIsSrgb) {
  test::TempDir dir;
  const std::string out = (dir / "bg.exr").string();
  const std::string scene = dir.write("empty.toml", "[image]\nwidth = 4\nheight = 2\n").string();
  const test::CliResult r =
      test::run_cli(fmt::format("render {} -q --background 0.5,0,1 -o {}", scene, out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image im = read_image(out);
  // The sRGB curve's inverse, written out: ((0.5 + 0.055) / 1.055)^2.4.
  const double half = std::pow((0.5 + 0.055) / 1.055, 2.4);
  for (const glm::vec3& p : im.pixels) {
    EXPECT_NEAR(p.x, half, 1e-6);
    EXPECT_EQ(p.y, 0.f);
    EXPECT_EQ(p.z, 1.f);
  }
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// compare --repeat times each core as render --repeat does: N frames, the first a warm-up.
TEST(CliCompare, RepeatTimesEachCoreOverNFrames) {
  test::TempDir dir;
  const auto stats = dir / "c.json";
  const test::CliResult r = test::run_cli(
      fmt::format("compare --width 48 --height 27 --repeat 3 -q --stats {}", stats.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json c = nlohmann::json::parse(test::read_bytes(stats));
  for (const char* core : {"a", "b"}) {
    EXPECT_EQ(c[core]["frames"], 3) << core;
    EXPECT_LE(c[core]["seconds"]["render_min"].get<double>(),
              c[core]["seconds"]["render"].get<double>())
        << core;
  }
}

}  // namespace
}  // namespace shadelab
