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
  Scene s = load_scene(test::source_dir() / "scenes" / (c.scene + ".toml"));
  // A sequence is held to it halfway, where the morph is a blend of its two meshes.
  if (s.animated()) s = scene_at_frame(s, s.animation.frames / 2);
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
        error_heat_map(r.raycast.image, r.scanline.image, std::max(r.metrics.max_error, 1 / 255.0)),
        diff.string());
    ADD_FAILURE() << "difference image: " << diff;
  }
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  for (const char* scene : {"default", "teapot", "bunny", "fandisk", "spheres", "sphere", "morph",
                            "curve", "textured"})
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
  EXPECT_EQ(found, (std::vector<std::string>{"bunny", "curve", "default", "fandisk", "morph",
                                             "sphere", "spheres", "teapot", "textured"}));
}

}  // namespace
}  // namespace shadelab
