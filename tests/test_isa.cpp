// Embree's kernels: the set shadelab says it runs is the set Embree runs (held to Embree's own
// device properties), SHADELAB_EMBREE_CONFIG is refused where Embree would run the wrong
// kernels or die of an illegal instruction, and every kernel set the CPU runs gives the native
// run's image. Canary.* is the suite's first test for each kernel set (tests/CMakeLists.txt):
// should its shadow or primary rays never end, every test that needs them is not run, so a
// hang costs one timeout, not one per test.
#include <gtest/gtest.h>

#include <embree3/rtcore.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cores/embree_device.h"
#include "cores/embree_isa.h"
#include "shadelab/error.h"
#include "shadelab/render.h"
#include "util.h"

namespace shadelab {
namespace {

// SHADELAB_EMBREE_CONFIG set for the test's scope, and what it was given back after.
class ScopedEmbreeConfig {
 public:
  explicit ScopedEmbreeConfig(const std::string& value) {
    if (const char* was = std::getenv(kName)) was_ = was;
    ::setenv(kName, value.c_str(), 1);
  }
  ~ScopedEmbreeConfig() {
    if (was_)
      ::setenv(kName, was_->c_str(), 1);
    else
      ::unsetenv(kName);
  }

 private:
  static constexpr const char* kName = "SHADELAB_EMBREE_CONFIG";
  std::optional<std::string> was_;
};

// A sphere over a plane, its shadow from a point light and from a directional one: shadow rays
// of every kind (a whole 16-lane packet of them, and packets with a few lanes), 4 samples a
// pixel, flat, Gouraud and Phong.
std::string shadowed_scene(const char* shading) {
  return fmt::format(R"(
ambient = [0.1, 0.1, 0.1]
[camera]
eye = [0, 3.5, 6]
look_at = [0, 0.6, 0]
fov_y = 40
[image]
width = 96
height = 72
[render]
spp = 4
shading = "{}"
[[lights]]
type = "point"
position = [-2, 5, 1.5]
shadows = true
[[lights]]
type = "directional"
direction = [0.3, -1, -0.2]
intensity = [0.4, 0.4, 0.4]
shadows = true
[[objects]]
shape = "sphere"
radius = 1.0
stacks = 24
slices = 48
translate = [0, 1.25, 0]
[[objects]]
shape = "plane"
size = 12.0
subdivisions = 4
)",
                     shading);
}

Frame render_shadowed(const char* shading) {
  const SceneFile scene = test::scene_from_toml(shadowed_scene(shading));
  const PreparedScene ps = prepare(scene);
  return render_frame(ps, FrameOptions()
                              .with_core(Core::Raycast)
                              .with_scene(&scene.scene)
                              .with_prims(true)
                              .with_shadows(true));
}

// The plane's point under the sphere (straight below it, in both lights' shadow) is darker than
// a point of the plane far from it: the shadow rays ran and ended.
TEST(Canary, ShadowAndPrimaryRaysEnd) {
  const Image image = render_shadowed("phong").image;
  // In both shadows: right of the sphere's foot; open: the plane's near left.
  const glm::vec3 under = image.at(50, 43), open = image.at(10, 64);
  EXPECT_LT(under.g * 2.f, open.g) << "under " << under.g << ", open " << open.g;
}

// Embree's own device properties say which kernels it chose: 8-wide packets natively from AVX
// on, 16-wide from AVX-512 on. The kernel set shadelab names agrees with them under every
// configuration this CPU can run.
TEST(Isa, TheKernelsNamedAreTheKernelsEmbreeRuns) {
  for (const char* isa : {"", "sse2", "sse4.2", "avx", "avx2", "avx512"}) {
    const std::string config = *isa ? fmt::format("isa={}", isa) : "";
    const EmbreeIsa named = embree_isa(config);
    if (!cpu_runs(named)) continue;
    const ScopedEmbreeConfig scoped(config);
    const EmbreeDevice device(1);
    SCOPED_TRACE(config);
    EXPECT_EQ(rtcGetDeviceProperty(device.get(), RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) != 0,
              named >= EmbreeIsa::Avx);
    EXPECT_EQ(device.native_ray16(), named == EmbreeIsa::Avx512);
    if (*isa) {
      EXPECT_STREQ(name_of(named), isa);
    }
  }
  EXPECT_EQ(embree_isa(""), cpu_embree_isa());
  EXPECT_EQ(embree_isa("max_isa=sse4.2"), std::min(cpu_embree_isa(), EmbreeIsa::Sse42));
  EXPECT_EQ(embree_isa("isa=avx, max_isa=sse42"), EmbreeIsa::Sse42);
  EXPECT_TRUE(cpu_runs(EmbreeIsa::Sse2));  // x86-64 has it
}

// The rule this machine may not be able to run: Embree's AVX-512 kernels trace shadow packets
// incoherent, for their coherent occlusion never ends (embree_device.h); every other set
// coherent, which ends and is faster. (On an AVX-512 machine the canary runs the rule itself.)
TEST(Isa, OcclusionIsTracedIncoherentInTheAvx512KernelsAlone) {
  for (EmbreeIsa isa : {EmbreeIsa::Sse2, EmbreeIsa::Sse42, EmbreeIsa::Avx, EmbreeIsa::Avx2})
    EXPECT_EQ(occlusion_ray_flags(isa), RTC_INTERSECT_CONTEXT_FLAG_COHERENT) << name_of(isa);
  EXPECT_EQ(occlusion_ray_flags(EmbreeIsa::Avx512), RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
  if (cpu_runs(EmbreeIsa::Avx512)) {
    const ScopedEmbreeConfig scoped("isa=avx512");
    EXPECT_EQ(EmbreeDevice(1).isa(), EmbreeIsa::Avx512);
  }
  const ScopedEmbreeConfig scoped("isa=sse4.2");
  EXPECT_EQ(EmbreeDevice(1).isa(), EmbreeIsa::Sse42);
}

std::string config_error(const std::string& config) {
  const ScopedEmbreeConfig scoped(config);
  try {
    EmbreeDevice device(1);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Embree takes an unknown kernel name for SSE2 and an ISA the CPU lacks as given (an illegal
// instruction at the first ray): both are refused, by name, before Embree sees them.
TEST(Isa, AConfigurationEmbreeWouldMisreadIsRefused) {
  EXPECT_EQ(config_error("isa=avx3"),
            "SHADELAB_EMBREE_CONFIG: isa=avx3: not one of Embree's kernel sets (sse2, sse4.2, "
            "avx, avx2, avx512)");
  EXPECT_EQ(config_error("threads=1,max_isa=neon"),
            "SHADELAB_EMBREE_CONFIG: max_isa=neon: not one of Embree's kernel sets (sse2, "
            "sse4.2, avx, avx2, avx512)");
  EXPECT_EQ(config_error("isa=AVX"), "(no error)");  // Embree's names in any case
  EXPECT_EQ(config_error("max_isa=avx512"), "(no error)");  // a cap above the CPU caps nothing
  if (!cpu_runs(EmbreeIsa::Avx512)) {
    const std::string e = config_error("isa=avx512");
    EXPECT_EQ(e.rfind("SHADELAB_EMBREE_CONFIG: isa=avx512: this CPU (", 0), 0u) << e;
    EXPECT_NE(e.find(fmt::format("cannot run it; it runs up to {}", name_of(cpu_embree_isa()))),
              std::string::npos)
        << e;
  }
  // The program: exit 2, the one line.
  const test::TempDir dir;
  const test::CliResult r = test::run_cli(
      fmt::format("render --width 8 --height 8 -q -o {}", (dir / "x.png").string()),
      "SHADELAB_EMBREE_CONFIG=isa=x");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err,
            "shadelab: error: SHADELAB_EMBREE_CONFIG: isa=x: not one of Embree's kernel sets "
            "(sse2, sse4.2, avx, avx2, avx512)\n");
  EXPECT_TRUE(test::directory_listing(dir.path()).empty());
}

// Every kernel set this CPU runs gives the native run's image: every sample sees the same
// triangle and the same lights, and its colour differs from the native one by at most 10⁻⁵ of
// itself. Not bit for bit: Embree's AVX2 and AVX-512 kernels compute the barycentrics with
// fused multiply-adds and its SSE and AVX kernels without, so u and v differ in their last bits
// (measured: 2.1·10⁻⁶ at most, Gouraud and Phong; flat, which reads no barycentric, is
// identical). The same kernels give the same bytes.
TEST(Isa, EveryKernelSetGivesTheNativeImage) {
  constexpr float kRelative = 1e-5f;
  for (const char* shading : {"flat", "gouraud", "phong"}) {
    const Frame native = render_shadowed(shading);
    for (EmbreeIsa isa : {EmbreeIsa::Sse2, EmbreeIsa::Sse42, EmbreeIsa::Avx, EmbreeIsa::Avx2,
                          EmbreeIsa::Avx512}) {
      if (!cpu_runs(isa)) continue;
      SCOPED_TRACE(fmt::format("{} under isa={}", shading, name_of(isa)));
      const ScopedEmbreeConfig scoped(fmt::format("isa={}", name_of(isa)));
      const Frame frame = render_shadowed(shading);
      EXPECT_TRUE(frame.prims == native.prims);
      EXPECT_TRUE(frame.shadows == native.shadows);
      ASSERT_EQ(frame.image.pixels.size(), native.image.pixels.size());
      std::size_t off = 0;
      for (std::size_t i = 0; i < frame.image.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) {
          const float a = native.image.pixels[i][c], b = frame.image.pixels[i][c];
          off += !(std::abs(a - b) <= kRelative * std::abs(a));
        }
      EXPECT_EQ(off, 0u);
      if (isa == cpu_embree_isa()) {
        EXPECT_TRUE(frame.image.pixels == native.image.pixels);
      }
    }
  }
}

// The linear pixels of an EXR, read by OpenImageIO (not shadelab's image module).
std::vector<float> exr_pixels(const std::string& path, int& width, int& height) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  width = in->spec().width, height = in->spec().height;
  std::vector<float> px(std::size_t(width) * height * 3);
  if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, px.data())) return {};
  return px;
}

// shadelab's own code built at another -march (.ci/run: the x86-64-v2 sanitizer build, no AVX
// and no FMA, beside this -march=native one) renders the example scenes as this build does:
// each core, each mode, every pixel within 10⁻⁴ (linear; measured on Zen 3 against the
// x86-64-v2 ASan build: 5.4·10⁻⁵ at most, Gouraud's shadows; no sample changed its triangle).
// Not bit for bit: the native build fuses multiply-adds that the portable one rounds twice.
TEST(Isa, AnotherBuildLevelRendersTheSameImages) {
  const char* other = std::getenv("SHADELAB_OTHER_BUILD");
  if (!other || !*other)
    GTEST_SKIP() << "SHADELAB_OTHER_BUILD names no other build's shadelab (.ci/run gives the "
                    "x86-64-v2 one)";
  const test::TempDir dir;
  const std::string scenes[] = {"teapot.toml", "shadows.toml", "textured.toml", "bunny.toml"};
  for (const std::string& scene : scenes)
    for (const char* core : {"raycast", "scanline"})
      for (const char* shading : {"flat", "gouraud", "phong"}) {
        SCOPED_TRACE(fmt::format("{} {} {}", scene, core, shading));
        const std::string path = (test::source_dir() / "scenes" / scene).string();
        const std::string args = fmt::format("render {} --core {} --shading {} --width 240 "
                                             "--height 135 -q -o",
                                             path, core, shading);
        const std::string a = (dir / "a.exr").string(), b = (dir / "b.exr").string();
        ASSERT_EQ(test::run_cli(fmt::format("{} {}", args, a)).exit_code, 0);
        const std::string command =
            fmt::format("ASAN_OPTIONS=detect_leaks=0 {} {} {} >/dev/null 2>&1 </dev/null", other,
                        args, b);
        ASSERT_EQ(std::system(command.c_str()), 0) << command;
        int wa = 0, ha = 0, wb = 0, hb = 0;
        const std::vector<float> pa = exr_pixels(a, wa, ha), pb = exr_pixels(b, wb, hb);
        ASSERT_FALSE(pa.empty());
        ASSERT_EQ(pa.size(), pb.size());
        std::size_t apart = 0;
        float worst = 0;
        for (std::size_t i = 0; i < pa.size(); ++i) {
          const float e = std::abs(pa[i] - pb[i]);
          worst = std::max(worst, e);
          apart += !(e <= 1e-4f);  // NaN too
        }
        EXPECT_EQ(apart, 0u) << "worst " << worst;
      }
}

}  // namespace
}  // namespace shadelab
