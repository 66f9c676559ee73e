// Frames too large for the machine are refused at once with the size they need (exit 3),
// instead of dying half-way: the scanline core's bins, and every frame's estimate.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "shadelab/render.h"
#include "util.h"

namespace shadelab {
namespace {

#if defined(__SANITIZE_ADDRESS__)
#define SKIP_UNDER_ASAN() GTEST_SKIP() << "ulimit -v and AddressSanitizer's shadow do not mix"
#else
#define SKIP_UNDER_ASAN() (void)0
#endif

// 262,145 copies of one triangle that covers a 4096² image: 2³² + 16,384 triangle–tile pairs.
// The 32-bit bin counters wrapped (a heap overflow under ASan, SIGSEGV in release); now the
// bins are counted in 64 bits and sized before they are allocated.
TEST(Memory, ScanlineBinsBeyondThirtyTwoBitsAreSizedFirst) {
  SKIP_UNDER_ASAN();
  test::TempDir dir;
  std::string off = "OFF\n3 262145 0\n-100 -100 -1\n300 -100 -1\n-100 300 -1\n";
  for (int i = 0; i < 262145; ++i) off += "3 0 1 2\n";
  dir.write("cover.off", off);
  const auto scene = dir.write(
      "cover.toml",
      "[camera]\neye = [0, 0, 1]\nlook_at = [0, 0, 0]\n[image]\nwidth = 4096\nheight = 4096\n"
      "[render]\ncore = \"scanline\"\nshading = \"flat\"\n[[objects]]\nmesh = \"cover.off\"\n");
  const auto out = dir / "out.png";
  const test::CliResult r = test::run_cli(
      fmt::format("render {} -q -o {}", scene.string(), out.string()), "ulimit -v 8000000;");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err.rfind("shadelab: error: scanline bins need 16 GiB (4294983680 triangle–tile "
                        "pairs over 16384 tiles); ",
                        0),
            0u)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

// The estimate against what the frame really takes: render --stats gives both, and the peak
// above a tiny frame's (the process's libraries, threads and scene) is the estimate within
// −25 % / +30 %, for a large ray-cast frame, a scanline frame of a mesh and a 16-spp frame.
TEST(Memory, TheEstimateIsTheMeasuredPeakWithinAMargin) {
  SKIP_UNDER_ASAN();  // its shadow memory is part of the peak
  test::TempDir dir;
  const auto stats = [&](const std::string& args) {
    const test::CliResult r = test::run_cli(fmt::format(
        "render {} -q -o {} --stats {}", args, (dir / "x.png").string(), (dir / "s.json").string()));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(test::read_bytes(dir / "s.json"))["memory"];
  };
  const std::string bunny = (test::source_dir() / "scenes/bunny.toml").string();
  const double base_default = stats("--width 16 --height 16")["peak_bytes"];
  const double base_bunny = stats(bunny + " --width 16 --height 16 --core scanline")["peak_bytes"];
  struct Case {
    std::string args;
    double base;
  };
  for (const Case& c : {Case{"--width 3000 --height 3000", base_default},
                        Case{bunny + " --width 2500 --height 2500 --core scanline", base_bunny},
                        Case{bunny + " --width 1200 --height 1200 --spp 16", base_bunny}}) {
    SCOPED_TRACE(c.args);
    const nlohmann::json m = stats(c.args);
    const double estimated = m["estimated_bytes"], grown = double(m["peak_bytes"]) - c.base;
    std::printf("memory %s: estimated %.1f MiB, grown %.1f MiB\n", c.args.c_str(), estimated / 1048576, grown / 1048576);
    EXPECT_GT(grown, 0.75 * estimated) << grown / estimated;
    EXPECT_LT(grown, 1.30 * estimated) << grown / estimated;
  }
}

TEST(Memory, FrameThatCannotFitIsExitThreeAtOnce) {
  // compare keeps each sample's triangle for both cores: 16384² · 256 · 4 bytes · 2 = 512 GiB.
  const test::CliResult r = test::run_cli("compare -q --width 16384 --height 16384 --spp 256");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err.rfind("shadelab: error: this frame needs an estimated ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("prims 512 GiB"), std::string::npos) << r.err;
}

TEST(Memory, HugeStillUnderAnAddressSpaceLimitIsRefused) {
  SKIP_UNDER_ASAN();
  test::TempDir dir;
  // The framebuffer alone is 16384² · 12 bytes = 3 GiB: more than `ulimit -v` 2.5 GiB allows.
  const test::CliResult r =
      test::run_cli(fmt::format("render -q --width 16384 --height 16384 --spp 256 -o {}/x.png",
                                dir.path().string()),
                    "ulimit -v 2600000;");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err.rfind("shadelab: error: this frame needs an estimated ", 0), 0u) << r.err;
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(Memory, InfoAndRenderShowTheEstimate) {
  test::TempDir dir;
  EXPECT_NE(test::run_cli("info").out.find("memory     estimated "), std::string::npos);
  const test::CliResult r =
      test::run_cli(fmt::format("render --width 32 --height 24 -o {}/x.png", dir.path().string()));
  EXPECT_NE(r.out.find("  memory  estimated "), std::string::npos) << r.out;
}

}  // namespace
}  // namespace shadelab
