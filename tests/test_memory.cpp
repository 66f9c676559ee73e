// Frames too large for the machine are refused at once with the size they need (exit 3),
// instead of dying half-way: the scanline core's bins, and every frame's estimate.
#include <gtest/gtest.h>

#include <fmt/format.h>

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

TEST(Memory, EstimateIsTheSumOfItsParts) {
  Scene scene = test::scene_from_toml(
      "[image]\nwidth = 200\nheight = 100\n[render]\nspp = 4\nthreads = 2\n"
      "[[objects]]\nshape = \"cube\"\n");
  const std::uint64_t pixels = 200 * 100, triangles = 12;
  std::uint64_t vertices = 0;
  for (const Object& o : scene.objects) vertices += o.mesh.positions.size() + o.mesh.normals.size();
  const FrameMemory one = estimate_frame_memory(scene, Core::Raycast);
  EXPECT_EQ(one.geometry, 64 * triangles + 48 * vertices);
  EXPECT_EQ(one.core, 120 * triangles);
  EXPECT_EQ(one.image, 18 * pixels);
  EXPECT_EQ(one.samples, 2u * 32 * 32 * 4 * (sizeof(Hit) + 12));
  EXPECT_EQ(one.prims, 0u);
  const FrameMemory both = estimate_frame_memory(scene, Core::Raycast, true, 2);
  EXPECT_EQ(both.prims, 2 * pixels * 4 * 4);
  EXPECT_EQ(both.core, 120 * triangles + 40 * vertices + 4 * triangles);
  EXPECT_EQ(both.total(), both.geometry + both.core + both.image + both.samples + both.prims);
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
