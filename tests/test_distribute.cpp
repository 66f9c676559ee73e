// A scene rendered in parts (render --distribute objects): the objects shared by weight, each
// part's samples kept with their depth, and the parts composited sample by sample — the image
// of the whole scene, to the bit. The same path over MPI is tested in test_mpi.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "base/share.h"
#include "frame/film.h"
#include "frame/frame_renderer.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "util.h"

namespace shadelab {
namespace {

TEST(Share, HeaviestFirstToTheLightestPart) {
  // 5 → part 0; 4 → 1; 3 → 1 (4 < 5); 3 → 0 (5 < 7); 3 → 1 (7 < 8): parts of 8 and 10.
  EXPECT_EQ(share_by_weight({5, 4, 3, 3, 3}, 2), (std::vector<int>{0, 1, 1, 0, 1}));
  // Equal weights go round the parts in index order; ties between parts go to the lower.
  EXPECT_EQ(share_by_weight({1, 1, 1, 1}, 3), (std::vector<int>{0, 1, 2, 0}));
  // More parts than items: the extra parts get nothing; one part gets everything.
  EXPECT_EQ(share_by_weight({2, 7}, 4), (std::vector<int>{1, 0}));
  EXPECT_EQ(share_by_weight({2, 7, 1}, 1), (std::vector<int>{0, 0, 0}));
  EXPECT_TRUE(share_by_weight({}, 2).empty());
}

TEST(Share, TheHeaviestPartIsWithinFourThirdsOfTheBest) {
  // Graham's bound on random weights against the lower bound max(total / parts, heaviest item).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> weight(1.0, 1000.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int parts = 2 + trial % 5;
    std::vector<double> w(std::size_t(3 + trial % 17));
    for (double& x : w) x = weight(rng);
    const std::vector<int> part = share_by_weight(w, parts);
    std::vector<double> load(std::size_t(parts), 0.0);
    double total = 0, heaviest = 0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      ASSERT_GE(part[i], 0);
      ASSERT_LT(part[i], parts);
      load[std::size_t(part[i])] += w[i], total += w[i], heaviest = std::max(heaviest, w[i]);
    }
    const double best_at_least = std::max(total / parts, heaviest);
    EXPECT_LE(*std::max_element(load.begin(), load.end()), 4.0 / 3.0 * best_at_least + 1e-9);
  }
}

TEST(Film, TheNearerSampleWinsAndATieGoesToTheFront) {
  const float miss = -std::numeric_limits<float>::infinity();
  const DepthSample front[] = {{-1.f, 1, 0, 0}, {-3.f, 1, 0, 0}, {-2.f, 1, 0, 0}, {miss, 1, 1, 1}};
  DepthSample back[] = {{-2.f, 0, 1, 0}, {-2.f, 0, 1, 0}, {-2.f, 0, 1, 0}, {-5.f, 0, 0, 1}};
  composite_nearer(front, back, 4);
  EXPECT_EQ(back[0].r, 1.f);  // the front's is nearer (depth 1 against 2)
  EXPECT_EQ(back[1].g, 1.f);  // the back's is nearer
  EXPECT_EQ(back[2].r, 1.f);  // as near: the front's
  EXPECT_EQ(back[3].b, 1.f);  // a miss is behind every hit
  EXPECT_EQ(back[3].nearness, -5.f);
}

// Two spheres that pass through each other and a plane behind them: where the spheres cross,
// neighbouring samples of one pixel see different objects, so the parts must be composited
// sample by sample, not pixel by pixel.
const char* const kCrossing =
    "[image]\nwidth = 120\nheight = 80\n[camera]\neye = [0.3, 0.8, 5]\n"
    "[render]\nspp = 4\n[[lights]]\nposition = [-2, 3, 4]\n"
    "[[objects]]\nshape = \"sphere\"\ntranslate = [-0.4, 0, 0]\n"
    "[[objects]]\nshape = \"sphere\"\nradius = 0.8\ntranslate = [0.5, 0.1, 0.3]\n"
    "[[objects]]\nshape = \"plane\"\nsize = 8\nrotate = [90, 0, 0]\ntranslate = [0, 0, -2]\n";

TEST(Film, ObjectsRenderedApartAndCompositedAreTheWholeScenesImage) {
  for (const char* core : {"raycast", "scanline"})
    for (const char* shading : {"flat", "gouraud", "phong"}) {
      SCOPED_TRACE(fmt::format("{} {}", core, shading));
      SceneFile whole = test::scene_from_toml(kCrossing);
      whole.render.core = *from_name<Core>(core);
      whole.render.shading = *from_name<ShadingMode>(shading);
      const PreparedScene ps = prepare(whole);
      const FrameOptions options = FrameOptions().with_core(whole.render.core).with_threads(2);
      const Image expected = render_frame(ps, options).image;

      // Objects 0 and 2 in one part, 1 in the other, as two ranks would have them.
      std::vector<PreparedScene> parts;
      Bounds bounds;
      for (const std::vector<std::size_t>& share :
           {std::vector<std::size_t>{0, 2}, std::vector<std::size_t>{1}}) {
        SceneFile part = whole;
        part.scene.objects.clear();
        for (std::size_t i : share) part.scene.objects.push_back(whole.scene.objects[i]);
        parts.push_back(prepare(part));
        bounds.add(bounds_of(parts.back().positions));
      }
      std::vector<SampleFilm> films(parts.size());
      for (std::size_t p = 0; p < parts.size(); ++p) {
        parts[p].camera =
            make_camera_frame(whole.scene.camera, whole.scene.image.width, whole.scene.image.height,
                              near_distance(whole.scene.camera, bounds));
        FrameShare share;
        share.film = &films[p];
        render_frame(parts[p], FrameOptions(options).with_share(share));
      }
      composite_nearer(films[0].samples.data(), films[1].samples.data(), films[1].samples.size());
      const Image composited = resolve_film(films[1], 2);
      ASSERT_EQ(composited.width, expected.width);
      ASSERT_EQ(composited.height, expected.height);
      std::size_t differ = 0;
      for (std::size_t i = 0; i < expected.pixels.size(); ++i)
        differ += composited.pixels[i] != expected.pixels[i];
      EXPECT_EQ(differ, 0u);
      // And a part alone is not the whole: the test can tell.
      const Image alone = resolve_film(films[0], 2);
      std::size_t alone_differ = 0;
      for (std::size_t i = 0; i < expected.pixels.size(); ++i)
        alone_differ += alone.pixels[i] != expected.pixels[i];
      EXPECT_GT(alone_differ, 1000u);
    }
}

// The scene read without geometry (each rank's first pass): every object's settings, an empty
// mesh, and its weight — a shape's exact triangle count, a mesh file's estimate from its header.
TEST(Share, ASceneReadWithoutGeometryWeighsItsObjects) {
  const std::string toml = fmt::format(
      "[[objects]]\nshape = \"sphere\"\nstacks = 10\nslices = 20\n"
      "[[objects]]\nmesh = \"{}\"\n",
      (test::source_dir() / "scenes/models/bunny.off").string());
  SceneLimits none;
  none.load_geometry = [](std::size_t) { return false; };
  const SceneFile outline = parse_scene(toml, "s.toml", ".", none);
  const SceneFile whole = parse_scene(toml, "s.toml", ".");
  ASSERT_EQ(outline.scene.objects.size(), 2u);
  for (const Object& o : outline.scene.objects) EXPECT_TRUE(o.mesh.positions.empty());
  EXPECT_EQ(outline.scene.objects[0].triangles, 2.0 * 20 * (10 - 1));  // 2·slices·(stacks − 1)
  EXPECT_EQ(outline.scene.objects[0].triangles,
            double(whole.scene.objects[0].mesh.triangle_count()));
  // The OFF header's face count; the loaded mesh has as many, less any degenerate faces.
  EXPECT_GE(outline.scene.objects[1].triangles,
            double(whole.scene.objects[1].mesh.triangle_count()));
  EXPECT_LE(outline.scene.objects[1].triangles,
            double(whole.scene.objects[1].mesh.triangle_count() +
                   whole.scene.objects[1].mesh.degenerate));
  // Only the objects asked for are loaded.
  SceneLimits second;
  second.load_geometry = [](std::size_t i) { return i == 1; };
  const SceneFile share = parse_scene(toml, "s.toml", ".", second);
  EXPECT_TRUE(share.scene.objects[0].mesh.positions.empty());
  EXPECT_EQ(share.scene.objects[1].mesh.triangle_count(),
            whole.scene.objects[1].mesh.triangle_count());
}

}  // namespace
}  // namespace shadelab
