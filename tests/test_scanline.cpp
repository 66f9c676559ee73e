// The scanline core: watertight coverage, the hard cases (each in both cores), and what
// screen-space interpolation gets wrong.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include <fmt/format.h>

#include "cores/scanline.h"
#include "frame/frame_renderer.h"
#include "shadelab/names.h"
#include "util.h"

namespace shadelab {
namespace {

// A camera at (0, 0, 5) looking at the origin, W×H, `spp`, and the text of more TOML.
SceneFile head_on(int width, int height, int spp, const char* shading = "gouraud",
              const std::string& more = "") {
  return test::scene_from_toml(fmt::format(R"(
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
fov_y = 40
[image]
width = {}
height = {}
[render]
shading = "{}"
spp = {}
[[lights]]
position = [1, 2, 6]
{}
)",
                                           width, height, shading, spp, more));
}

// A grid of (nx × ny) cells over [−sx, sx] × [−sy, sy] at z = 0, interior vertices jittered by
// up to `jitter` of a cell in x and y, each cell cut along a random diagonal. Below 0.25 every
// cell stays convex, so the triangles tile the rectangle without overlapping.
Mesh jittered_grid(int nx, int ny, double sx, double sy, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::bernoulli_distribution coin(0.5);
  Mesh m;
  const double cx = 2 * sx / nx, cy = 2 * sy / ny;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const bool inner = i > 0 && i < nx && j > 0 && j < ny;
      m.positions.emplace_back(-sx + cx * (i + (inner ? u(rng) : 0)),
                               -sy + cy * (j + (inner ? u(rng) : 0)), 0.0);
    }
  const auto at = [&](int i, int j) { return std::uint32_t(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const std::uint32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (coin(rng))
        m.triangles.push_back({a, b, c}), m.triangles.push_back({a, c, d});
      else
        m.triangles.push_back({a, b, d}), m.triangles.push_back({b, c, d});
    }
  return m;
}

// Every image sample's coverage count under the scanline core.
std::vector<std::uint32_t> coverage_of(const SceneFile& s) {
  const PreparedScene ps = prepare(s);
  std::vector<std::uint32_t> counts(std::size_t(ps.camera.width) * ps.camera.height * ps.spp, 0);
  auto core = std::make_shared<ScanlineCore>(ps);
  core->count_coverage(counts.data());
  FrameRenderer(ps, core, 0, false).render();
  return counts;
}

TEST(Watertight, JitteredGridIsCoveredExactlyOnceAndRaysMissNothing) {
  for (int spp : {1, 4}) {
    for (double tilt : {0.0, 35.0}) {
      SceneFile s = head_on(320, 240, spp);
      Object o = test::object_from(jittered_grid(100, 80, 6.0, 5.0, 0.24, 11 + spp));
      o.transform.rotate_deg = {tilt, tilt / 2, 0};
      s.scene.objects.push_back(o);
      ASSERT_GT(s.scene.objects[0].mesh.triangle_count(), 9000u);
      const std::vector<std::uint32_t> counts = coverage_of(s);
      std::size_t twice = 0, never = 0;
      for (std::uint32_t c : counts) twice += c > 1, never += c == 0;
      EXPECT_EQ(twice, 0u) << "spp " << spp << ", tilt " << tilt;
      EXPECT_EQ(never, 0u) << "spp " << spp << ", tilt " << tilt;
      const test::CoreComparison r = test::compare_cores(s);
      EXPECT_EQ(std::count(r.raycast.prims.begin(), r.raycast.prims.end(), Hit::kMiss), 0);
      EXPECT_TRUE(r.passes());
    }
  }
}

// fov 90° and a camera 1 unit away put NDC on the world's x and y: with 64×64 pixels, vertex
// (x, y) lands on pixel (32 + 32x, 32 − 32y) exactly.
SceneFile pixel_aligned(const char* shading) {
  return test::scene_from_toml(fmt::format(R"(
[camera]
eye = [0, 0, 1]
look_at = [0, 0, 0]
fov_y = 90
[image]
width = 64
height = 64
[render]
shading = "{}"
[[lights]]
position = [0.3, 0.2, 2]
)",
                                           shading));
}

TEST(Watertight, EdgesThroughPixelCentres) {
  // Grid edges at multiples of 1/32 offset by 1/64 run along rows and columns of pixel centres.
  SceneFile s = pixel_aligned("gouraud");
  Mesh m = jittered_grid(32, 32, 1.0 + 1.0 / 64, 1.0 + 1.0 / 64, 0.0, 3);
  s.scene.objects.push_back(test::object_from(m));
  const std::vector<std::uint32_t> counts = coverage_of(s);
  EXPECT_EQ(std::count(counts.begin(), counts.end(), 1u), std::ptrdiff_t(counts.size()));
  const test::CoreComparison r = test::compare_cores(s);
  EXPECT_EQ(std::count(r.raycast.prims.begin(), r.raycast.prims.end(), Hit::kMiss), 0);
  // Which of two triangles owns a sample on their shared edge is a convention (the fill rule
  // here, traversal order in Embree); Gouraud's colour is continuous there, so the images agree.
  EXPECT_TRUE(r.passes()) << r.metrics.max_error;
}

// The top-left rule itself, not only that a shared edge's sample has one owner: a lone triangle
// whose three edges run through pixel centres owns the samples on its top and left edges and
// not those on its bottom-right edge or its bottom and right corners.
TEST(Watertight, TheFillRuleIsTopLeft) {
  SceneFile s = pixel_aligned("flat");
  // Pixel (8.5, 8.5), (8.5, 24.5), (24.5, 8.5): a top edge on row 8's centres, a left edge on
  // column 8's, and the hypotenuse x + y = 33 through centres such as (16.5, 16.5).
  const auto world = [](double px, double py) {
    return glm::vec3(float((px - 32) / 32), float((32 - py) / 32), 0.f);
  };
  Mesh m;
  m.positions = {world(8.5, 8.5), world(8.5, 24.5), world(24.5, 8.5)};
  m.triangles = {{0, 1, 2}};
  m.polygons = {0};
  s.scene.objects.push_back(test::object_from(m));
  const std::vector<std::uint32_t> counts = coverage_of(s);
  const auto covered = [&](int i, int j) { return counts[std::size_t(j) * 64 + i] == 1; };
  EXPECT_TRUE(covered(8, 8));    // the top-left corner
  EXPECT_TRUE(covered(16, 8));   // on the top edge
  EXPECT_TRUE(covered(23, 8));   // the top edge's last sample before the right corner
  EXPECT_FALSE(covered(24, 8));  // the right corner (on the hypotenuse)
  EXPECT_TRUE(covered(8, 16));   // on the left edge
  EXPECT_TRUE(covered(8, 23));
  EXPECT_FALSE(covered(8, 24));  // the bottom corner
  EXPECT_FALSE(covered(16, 16)); // on the hypotenuse: a bottom-right edge
  EXPECT_FALSE(covered(12, 20)); // on it too
  EXPECT_TRUE(covered(15, 16));  // just inside it
  EXPECT_TRUE(covered(12, 12));  // inside
  EXPECT_FALSE(covered(7, 12));  // left of the left edge
  EXPECT_FALSE(covered(12, 7));  // above the top edge
}

TEST(HardCases, TriangleCrossingTheNearPlane) {
  // A floor that runs from behind the eye to the horizon: cut at the near plane, nothing wraps.
  SceneFile s = test::scene_from_toml(R"(
[camera]
eye = [0, 0.5, 0]
look_at = [0, 0.3, -5]
fov_y = 60
[image]
width = 160
height = 120
background = [0.1, 0.2, 0.3]
[[lights]]
position = [0, 3, -2]
[[objects]]
shape = "plane"
size = 200
subdivisions = 2
)");
  for (ShadingMode mode : {ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong}) {
    s.render.shading = mode;
    const test::CoreComparison r = test::compare_cores(s);
    EXPECT_TRUE(r.passes()) << name_of(mode) << " max " << r.metrics.max_error;
    EXPECT_GE(r.metrics.visibility_agreement, 0.9999) << name_of(mode);
    // The top row is sky in both: a wrapped-around triangle would paint it.
    for (int x = 0; x < 160; ++x)
      ASSERT_EQ(r.scanline.image.at(x, 0), glm::vec3(0.1f, 0.2f, 0.3f)) << x;
  }
}

TEST(HardCases, NearPlaneCutLooksTheSameInBoth) {
  // A plane slanting away from the camera, cut by near = 4.5 across the middle of the image.
  SceneFile s = head_on(160, 120, 4, "phong", R"(
[[objects]]
shape = "plane"
size = 6
subdivisions = 3
rotate = [60, 0, 0]
)");
  s.scene.camera.near = 4.5;
  const test::CoreComparison r = test::compare_cores(s);
  EXPECT_TRUE(r.passes()) << r.metrics.max_error;
  EXPECT_GE(r.metrics.visibility_agreement, 0.9999);
  std::size_t misses = std::count(r.scanline.prims.begin(), r.scanline.prims.end(), Hit::kMiss);
  EXPECT_GT(misses, 10000u) << "the cut must remove the near half";
}

TEST(HardCases, EyeInsideAClosedMesh) {
  SceneFile s = head_on(128, 96, 1, "phong", R"(
[[objects]]
shape = "sphere"
radius = 8
stacks = 24
slices = 48
)");
  s.scene.lights[0].position = {0.5, 0.5, 5.5};
  s.scene.camera.look_at = {0, 0, 6};
  const test::CoreComparison r = test::compare_cores(s);
  EXPECT_TRUE(r.passes()) << r.metrics.max_error;
  EXPECT_GE(r.metrics.visibility_agreement, 0.9999);
  EXPECT_EQ(std::count(r.scanline.prims.begin(), r.scanline.prims.end(), Hit::kMiss), 0);
  EXPECT_EQ(std::count(r.raycast.prims.begin(), r.raycast.prims.end(), Hit::kMiss), 0);
}

TEST(HardCases, SubPixelTriangles) {
  // 130k triangles in a sphere ~60 pixels across: most are far smaller than a pixel.
  SceneFile s = head_on(128, 128, 4, "phong", R"(
[[objects]]
shape = "sphere"
radius = 0.8
stacks = 256
slices = 256
)");
  const test::CoreComparison r = test::compare_cores(s);
  EXPECT_TRUE(r.passes()) << r.metrics.max_error;
  EXPECT_GE(r.metrics.visibility_agreement, 0.9999);
}

TEST(HardCases, Slivers) {
  // A fan of 7854 triangles whose apex angle is 1e-4 rad, covering a 45° wedge.
  Mesh m;
  m.positions.emplace_back(-1.5f, -1.0f, 0.f);
  const int n = 7854;
  for (int i = 0; i <= n; ++i) {
    const double a = 1e-4 * i;
    m.positions.emplace_back(-1.5 + 4.0 * std::cos(a), -1.0 + 4.0 * std::sin(a), 0.0);
  }
  for (int i = 0; i < n; ++i)
    m.triangles.push_back({0, std::uint32_t(i + 1), std::uint32_t(i + 2)});
  for (int spp : {1, 4}) {
    SceneFile s = head_on(200, 150, spp);
    s.scene.objects.push_back(test::object_from(m));
    const std::vector<std::uint32_t> counts = coverage_of(s);
    EXPECT_EQ(std::count_if(counts.begin(), counts.end(), [](std::uint32_t c) { return c > 1; }),
              0);
    const test::CoreComparison r = test::compare_cores(s);
    EXPECT_TRUE(r.passes()) << r.metrics.max_error;
    // Slivers make every sample near an edge: visibility may swap between neighbours of equal
    // colour, but the pixels agree.
    EXPECT_GE(r.metrics.visibility_agreement, 0.99);
  }
}

TEST(HardCases, VerticesAMillionPixelsOffScreen) {
  // Two triangles of a quad whose corners project 10⁶ pixels beyond the image.
  SceneFile s = head_on(160, 120, 4, "gouraud");
  const double half_width =
      5.0 * std::tan(20.0 * M_PI / 180.0) * 160.0 / 120.0;  // world units at z = 0
  const double far = half_width * (1e6 / 80.0);
  Mesh m;
  m.positions = {
      {-far, -far * 0.7, 0}, {far, -far * 0.9, 0}, {far * 1.1, far, 0}, {-far, far * 0.8, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  s.scene.objects.push_back(test::object_from(m));
  const std::vector<std::uint32_t> counts = coverage_of(s);
  EXPECT_EQ(std::count(counts.begin(), counts.end(), 1u), std::ptrdiff_t(counts.size()));
  const test::CoreComparison r = test::compare_cores(s);
  EXPECT_TRUE(r.passes()) << r.metrics.max_error;
  EXPECT_GE(r.metrics.visibility_agreement, 0.9999);
}

TEST(HardCases, MeshFarFromTheOriginViewedUpClose) {
  const auto scene = [](double offset) {
    SceneFile s = test::scene_from_toml(R"(
[image]
width = 160
height = 120
[[lights]]
position = [1, 3, 2]
[[objects]]
shape = "teapot"
tessellation = 8
scale = 0.5
)");
    s.scene.camera.eye = glm::dvec3(0.9, 1.1, 1.1) + offset;
    s.scene.camera.look_at = glm::dvec3(0.0, 0.6, 0.0) + offset;
    s.scene.lights[0].position += offset;
    s.scene.objects[0].transform.translate = glm::dvec3(offset);
    return s;
  };
  const test::CoreComparison at_origin = test::compare_cores(scene(0.0)),
                             far = test::compare_cores(scene(1e4));
  EXPECT_TRUE(far.passes()) << far.metrics.max_error;
  EXPECT_GE(far.metrics.visibility_agreement, 0.9999);
  EXPECT_LT(compare_images(at_origin.scanline.image, far.scanline.image, 1e-5).max_error, 1e-5);
  EXPECT_LT(compare_images(at_origin.raycast.image, far.raycast.image, 1e-5).max_error, 1e-5);
}

TEST(Scanline, ThreadCountDoesNotChangeOneBit) {
  SceneFile s = load_scene(test::source_dir() / "scenes/teapot.toml");
  s.scene.image.width = 300;
  s.scene.image.height = 200;
  s.render.spp = 4;
  const PreparedScene ps = prepare(s);
  const FrameOptions options = FrameOptions().with_core(Core::Scanline).with_prims(true);
  const Frame one = render_frame(ps, FrameOptions(options).with_threads(1));
  const Frame two = render_frame(ps, FrameOptions(options).with_threads(2));
  EXPECT_EQ(std::memcmp(one.image.pixels.data(), two.image.pixels.data(),
                        one.image.pixels.size() * sizeof(glm::vec3)),
            0);
  EXPECT_EQ(one.prims, two.prims);
}

TEST(Scanline, ZeroAreaTrianglesProduceNothing) {
  SceneFile s = head_on(64, 64, 1);
  Mesh m;
  m.positions = {{-1, -1, 0}, {1, 1, 0}, {0.5f, 0.5f, 0}, {-1, 1, 0}, {1, -1, 0}};
  m.triangles = {{0, 1, 2}};  // collinear: refused by prepare, and by the scanline core besides
  m.triangles.push_back({3, 4, 0});
  s.scene.objects.push_back(test::object_from(m));
  const PreparedScene ps = prepare(s);
  EXPECT_EQ(ps.triangle_count(), 1u);
  EXPECT_EQ(ps.degenerate, 1u);
  // A triangle seen exactly edge-on has zero area on screen.
  SceneFile edge = head_on(64, 64, 1);
  Mesh e;
  e.positions = {{-1, 0, -1}, {1, 0, -1}, {0, 0, 1}};
  e.triangles = {{0, 1, 2}};
  edge.scene.camera.eye = {0, 0, 5};
  edge.scene.objects.push_back(test::object_from(e));
  const std::vector<std::uint32_t> counts = coverage_of(edge);
  EXPECT_EQ(std::count(counts.begin(), counts.end(), 0u), std::ptrdiff_t(counts.size()));
}

// A 1-quad plane with very different colours at its corners (a point light close to one), so
// that Gouraud interpolation has something to get wrong.
SceneFile gouraud_plane(double tilt_deg) {
  SceneFile s = head_on(200, 150, 1, "gouraud",
                    fmt::format(R"(
[[objects]]
shape = "plane"
size = 8
rotate = [{}, 0, 0]
)",
                                90.0 - tilt_deg));
  s.scene.lights[0].position = {-3.5, 0.6, 3.5};
  s.scene.lights[0].attenuation = {0.2f, 0.f, 0.5f};
  return s;
}

TEST(ScreenSpaceInterpolation, IsWrongAtGrazingAnglesAndExactHeadOn) {
  const auto error_of = [](const SceneFile& s) {
    const PreparedScene ps = prepare(s);
    const Frame perspective =
        render_frame(ps, FrameOptions().with_core(Core::Scanline));
    const Frame screen = render_frame(ps, FrameOptions().with_core(Core::Scanline).with_interp(Interp::Screen));
    return compare_images(perspective.image, screen.image, 1.0 / 255.0);
  };
  const Comparison head_on_error = error_of(gouraud_plane(0.0));   // parallel to the image
  const Comparison grazing_error = error_of(gouraud_plane(75.0));  // 15° from edge-on
  EXPECT_LT(head_on_error.max_error, 1e-5);
  EXPECT_GT(grazing_error.max_error, 0.05);
  EXPECT_GT(grazing_error.over_fraction, 0.05);
  // The perspective-correct image is the ray-cast core's.
  EXPECT_TRUE(test::compare_cores(gouraud_plane(75.0)).passes());
}

}  // namespace
}  // namespace shadelab
