// The two cores against each other on every example scene: the same mathematical image.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "scene/animation.h"
#include "shadelab/names.h"
#include "util.h"

namespace shadelab {
namespace {

struct Case {
  std::string scene;
  ShadingMode mode;
  int spp;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.scene << " " << name_of(c.mode) << " " << c.spp << "spp";
}

class Agreement : public ::testing::TestWithParam<Case> {};

TEST_P(Agreement, ComparePassesWithTheDefaults) {
  const Case& c = GetParam();
  SceneFile s = load_scene(test::source_dir() / "scenes" / (c.scene + ".toml"));
  // A sequence is held to it halfway, where the morph is a blend of its two meshes.
  if (s.scene.animated()) s.scene = scene_at_frame(s.scene, s.scene.animation.frames / 2);
  // Shadows are where the cores differ by design (rays against maps: Shadows, below); without
  // them a shadow scene is the same mathematical image in both.
  for (LightDesc& l : s.scene.lights) l.shadows = false;
  s.render.shading = c.mode;
  s.render.spp = c.spp;
  const test::CoreComparison r = test::compare_cores(s);
  EXPECT_TRUE(r.passes()) << r.metrics.over_threshold << " pixels off, max " << r.metrics.max_error
                          << " at (" << r.metrics.max_x << ", " << r.metrics.max_y << ")";
  EXPECT_GE(r.metrics.visibility_agreement, 0.9999);
  if (!r.passes()) {
    const auto diff =
        std::filesystem::temp_directory_path() /
        fmt::format("shadelab-agreement-{}-{}-{}spp-diff.png", c.scene, name_of(c.mode), c.spp);
    write_image(
        error_heat_map(r.raycast.image, r.scanline.image,
                       HeatScale{false, std::max(r.metrics.max_error, 1 / 255.0)}),
        diff.string());
    ADD_FAILURE() << "difference image: " << diff;
  }
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  for (const char* scene : {"default", "teapot", "bunny", "fandisk", "spheres", "sphere", "morph",
                            "curve", "textured", "shadows", "shadow_pole", "shadow_grazing",
                            "bunny_shadow"})
    for (ShadingMode m : {ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong})
      for (int spp : {1, 4}) cases.push_back({scene, m, spp});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(EveryScene, Agreement, ::testing::ValuesIn(all_cases()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return info.param.scene + "_" + name_of(info.param.mode) + "_" +
                                  std::to_string(info.param.spp) + "spp";
                         });

TEST(Agreement, EveryExampleSceneIsCovered) {
  // A scene added to scenes/ must be added to the list above.
  std::vector<std::string> found;
  for (const auto& e : std::filesystem::directory_iterator(test::source_dir() / "scenes"))
    if (e.path().extension() == ".toml") found.push_back(e.path().stem().string());
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, (std::vector<std::string>{"bunny", "bunny_shadow", "curve", "default",
                                             "fandisk", "morph", "shadow_grazing", "shadow_pole",
                                             "shadows", "sphere", "spheres", "teapot",
                                             "textured"}));
}

// With their shadows, the example scenes' two cores differ only where a 2048² map and a ray
// decide a shadow's edge differently: at most 0.5 % of the samples both hit see the shadowing
// light differently (measured at 640×360: 0.01–0.33 %, the most on the bunny's own terminator in
// Gouraud), in every mode, and at most as many pixels are off.
TEST(Agreement, ShadowMapsAndRaysDifferOnlyAtShadowEdges) {
  for (const char* name : {"shadows", "shadow_pole", "shadow_grazing", "bunny_shadow"})
    for (ShadingMode m : {ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong}) {
      SCOPED_TRACE(fmt::format("{} {}", name, name_of(m)));
      SceneFile s = load_scene(test::source_dir() / "scenes" / (std::string(name) + ".toml"));
      s.render.shading = m;
      s.scene.image.width = 640, s.scene.image.height = 360;
      const PreparedScene ps = prepare(s);
      ASSERT_EQ(ps.lighting.shadow_lights, 1);
      Frame f[2];
      for (int i = 0; i < 2; ++i)
        f[i] = render_frame(ps, FrameOptions()
                                    .with_core(i ? Core::Scanline : Core::Raycast)
                                    .with_prims(true)
                                    .with_shadows(true));
      const ShadowComparison sh = compare_shadows(f[0].shadows, f[1].shadows, 1);
      EXPECT_GT(sh.samples, std::size_t(640 * 360 / 3));
      EXPECT_LE(sh.fraction(), 0.005) << sh.differ << " of " << sh.samples;
      const Comparison c = compare_images(f[0].image, f[1].image, 1 / 255.0, f[0].prims, f[1].prims);
      EXPECT_GE(c.visibility_agreement, 0.9999);
      EXPECT_LE(c.over_fraction, 0.005);
    }
}

}  // namespace
}  // namespace shadelab
