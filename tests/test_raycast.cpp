// The ray-cast core: coverage against the closed-form silhouette, precision far from the
// origin, and the same bytes for any thread count.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "cores/raycast.h"
#include "cores/registry.h"
#include "shadelab/names.h"
#include "util.h"

namespace shadelab {
namespace {

TEST(Raycast, SphereSilhouetteCoversItsProjectedDisc) {
  // A sphere of radius r at distance D subtends a cone of half-angle asin(r/D), which meets the
  // image plane in a disc of radius tan(asin(r/D)) / tan(fov/2) · H/2 pixels. White ambient-only
  // material on black: the image's sum is the covered area in pixels.
  const double r = 1.0, D = 4.0, fov = 40.0;
  const int W = 320, H = 320;
  const SceneFile s = test::scene_from_toml(R"(
ambient = [1, 1, 1]
[camera]
eye = [0, 0, 4]
look_at = [0, 0, 0]
fov_y = 40
[image]
width = 320
height = 320
[render]
shading = "flat"
spp = 16
[materials.white]
ka = [1, 1, 1]
kd = [0, 0, 0]
ks = [0, 0, 0]
[[objects]]
shape = "sphere"
radius = 1
stacks = 256
slices = 512
material = "white"
)");
  const Image im = test::render_raycast(s);
  double covered = 0;
  for (const glm::vec3& p : im.pixels) covered += p.x;
  const double radius_px = std::tan(std::asin(r / D)) / std::tan(fov * M_PI / 360.0) * H / 2;
  const double expected = M_PI * radius_px * radius_px;
  EXPECT_NEAR(covered / expected, 1.0, 0.005);
  (void)W;
}

// The teapot on a plane, under a point light, with everything moved by `offset`.
SceneFile moved_scene(double offset, const char* mode) {
  const std::string o = std::to_string(offset);
  return test::scene_from_toml(std::string(R"(
[camera]
eye = [)") + std::to_string(3.0 + offset) +
                               ", " + std::to_string(2.5 + offset) + ", " +
                               std::to_string(4.0 + offset) +
                               R"(]
look_at = [)" + o + ", " + std::to_string(0.6 + offset) +
                               ", " + o + R"(]
[image]
width = 160
height = 120
[render]
shading = ")" + mode + R"("
[[lights]]
type = "point"
position = [)" + std::to_string(-2.0 + offset) +
                               ", " + std::to_string(5.0 + offset) + ", " +
                               std::to_string(3.0 + offset) + R"(]
[[objects]]
shape = "teapot"
tessellation = 6
scale = 0.5
translate = [)" + o + ", " + o +
                               ", " + o + R"(]
[[objects]]
shape = "plane"
size = 6
translate = [)" + o + ", " + o +
                               ", " + o + R"(]
)");
}

TEST(Raycast, SceneMovedWithItsCameraGivesTheSameImage) {
  for (const char* mode : {"flat", "gouraud", "phong"}) {
    const Image a = test::render_raycast(moved_scene(0.0, mode));
    const Image b = test::render_raycast(moved_scene(1e4, mode));
    EXPECT_LT(compare_images(a, b, 1e-5).max_error, 1e-5) << mode;
  }
}

TEST(Raycast, ThreadCountDoesNotChangeOneBit) {
  for (const char* mode : {"flat", "gouraud", "phong"}) {
    SceneFile s = moved_scene(0.0, mode);
    s.render.spp = 4;
    const Image one = test::render_raycast(s, 1), two = test::render_raycast(s, 2);
    ASSERT_EQ(one.pixels.size(), two.pixels.size());
    EXPECT_EQ(
        std::memcmp(one.pixels.data(), two.pixels.data(), one.pixels.size() * sizeof(glm::vec3)), 0)
        << mode;
  }
}

// A plane `size` across at z = 0, facing an eye at z = 5, in a 16×16 image.
SceneFile plane_facing_the_eye(double size) {
  return test::scene_from_toml(fmt::format(R"(
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
[image]
width = 16
height = 16
[[objects]]
shape = "plane"
size = {}
rotate = [90, 0, 0]
)",
                                           size));
}

TEST(Raycast, HitsCarryBarycentricsAndViewDepth) {
  // A plane at z = 0 seen from z = 5: every hit's depth is 5 (t is view depth).
  const SceneFile s = plane_facing_the_eye(100);
  const PreparedScene ps = prepare(s);
  const RaycastCore core(ps);
  SampleBuffer buffer;
  buffer.resize(64, false);
  TileHits hits = buffer.hits();
  core.trace_tile({0, 0, 8, 8}, hits);
  // The barycentrics rebuild the hit point: (1 − b1 − b2)·v0 + b1·v1 + b2·v2 of the triangle hit
  // is where the pixel's ray meets the plane, in closed form from the camera (fov 40°, square:
  // x = ndc_x · tan 20° · 5, y = ndc_y · tan 20° · 5, 5 in front of the eye).
  const double tan_half = std::tan(20.0 * 3.14159265358979323846 / 180.0);
  for (std::size_t i = 0; i < 64; ++i) {
    const Hit h = hits.at(i);
    ASSERT_NE(h.prim, Hit::kMiss);
    EXPECT_NEAR(h.depth, 5.0f, 1e-5);
    // Embree's watertight test may return barycentrics a few ulp outside [0, 1] on an edge.
    EXPECT_GE(h.b1, -1e-6f);
    EXPECT_GE(h.b2, -1e-6f);
    EXPECT_LE(h.b1 + h.b2, 1.f + 1e-6f);
    const int x = int(i % 8), y = int(i / 8);
    const glm::dvec3 want(((x + 0.5) / 8.0 - 1.0) * tan_half * 5.0,
                          (1.0 - (y + 0.5) / 8.0) * tan_half * 5.0, -5.0);  // eye-relative
    const glm::uvec3 t = ps.triangles[h.prim];
    const glm::dvec3 got = (1.0 - h.b1 - h.b2) * glm::dvec3(ps.positions[t.x]) +
                           double(h.b1) * glm::dvec3(ps.positions[t.y]) +
                           double(h.b2) * glm::dvec3(ps.positions[t.z]);
    EXPECT_LT(glm::length(got - want), 1e-4) << x << ", " << y;
  }
}

// A sample that hits nothing is a miss with b1 = b2 = 0 and depth ∞ (hits.h) in both triangle
// cores, whatever its thread's buffer held from an earlier tile: here NaN everywhere. (Embree
// leaves a missed ray's u and v as they were; the ray-cast core once passed on a stack frame's
// leftovers, which the shading core's shadowed Gouraud turned into a NaN background pixel.)
TEST(Raycast, AMissIsZeroBarycentricsWhateverTheBufferHeld) {
  // A small plane in the middle of a 16×16 frame: a ring of misses round it; and in the middle
  // of a 96×96 frame, whose corner tile no triangle reaches (the scanline core writes such a
  // tile's misses at once, without scanning).
  struct Case {
    int size;
    Tile tile;
    bool hits_too;
  };
  for (const Case& c : {Case{16, Tile{0, 0, 8, 8}, true}, Case{96, Tile{0, 0, 32, 32}, false}}) {
    SceneFile s = plane_facing_the_eye(1);
    s.scene.image.width = s.scene.image.height = c.size;
    const PreparedScene ps = prepare(s);
    for (const Core core : {Core::Raycast, Core::Scanline}) {
      SCOPED_TRACE(fmt::format("{}, {}²", name_of(core), c.size));
      const std::unique_ptr<TileKernel> kernel = make_kernel(core, ps, CoreOptions{});
      kernel->begin_frame(1);
      const std::size_t n = c.tile.pixels();
      SampleBuffer buffer;
      buffer.resize(n, false);
      TileHits hits = buffer.hits();
      const float nan = std::numeric_limits<float>::quiet_NaN();
      std::fill(hits.b1, hits.b1 + n, nan);
      std::fill(hits.b2, hits.b2 + n, nan);
      std::fill(hits.depth, hits.depth + n, nan);
      kernel->trace_tile(c.tile, hits);
      std::size_t misses = 0, hit = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const Hit h = hits.at(i);
        if (h.prim != kMiss) {
          ++hit;
          EXPECT_TRUE(std::isfinite(h.b1) && std::isfinite(h.b2) && std::isfinite(h.depth)) << i;
          continue;
        }
        ++misses;
        EXPECT_EQ(h.b1, 0.f) << i;
        EXPECT_EQ(h.b2, 0.f) << i;
        EXPECT_EQ(h.depth, std::numeric_limits<float>::infinity()) << i;
      }
      EXPECT_GT(misses, 0u);
      EXPECT_EQ(hit > 0, c.hits_too);
    }
  }
}

TEST(Raycast, NearPlaneHidesWhatIsCloser) {
  // camera.near is a view depth: a plane at depth 5 vanishes when near = 6.
  const char* scene = R"(
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
near = %s
[image]
width = 8
height = 8
[[objects]]
shape = "plane"
size = 100
rotate = [90, 0, 0]
)";
  char buf[512];
  std::snprintf(buf, sizeof buf, scene, "4.9");
  const Image seen = test::render_raycast(test::scene_from_toml(buf));
  std::snprintf(buf, sizeof buf, scene, "6");
  const Image hidden = test::render_raycast(test::scene_from_toml(buf));
  EXPECT_GT(seen.at(4, 4).x, 0.f);
  EXPECT_EQ(hidden.at(4, 4), glm::vec3(0.f));
}

}  // namespace
}  // namespace shadelab
