// Closed forms of the illumination model: a plane facing the camera, lit from a known angle.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <fmt/format.h>

#include "shading/shading.h"
#include "tile/hits.h"
#include "tile/tiles.h"
#include "util.h"

namespace shadelab {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A 100×100 plane at z = 0 facing a camera at (0, 0, 5); 65×65 pixels so that pixel (32, 32)
// looks exactly along the axis.
std::string plane_scene(const std::string& shading, const std::string& material,
                        const std::string& lights, const std::string& specular = "phong") {
  return fmt::format(R"(
ambient = [0.2, 0.3, 0.4]
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
fov_y = 30
[image]
width = 65
height = 65
[render]
shading = "{}"
specular = "{}"
[materials.m]
{}
{}
[[objects]]
shape = "plane"
size = 100
rotate = [90, 0, 0]
material = "m"
)",
                     shading, specular, material, lights);
}

TEST(Illumination, PlaneUnderDirectionalLightIsAmbientPlusLambert) {
  const double theta = 35.0 * kPi / 180.0;
  const std::string light = fmt::format(
      "[[lights]]\ntype = \"directional\"\ndirection = [{:.17g}, 0, {:.17g}]\nintensity = [0.9, "
      "0.8, 0.7]",
      -std::sin(theta), -std::cos(theta));
  const std::string mat = "ka = [0.5, 0.6, 0.7]\nkd = [0.3, 0.4, 0.5]\nks = [0, 0, 0]";
  const glm::dvec3 expected =
      glm::dvec3(0.5, 0.6, 0.7) * glm::dvec3(0.2, 0.3, 0.4) +
      glm::dvec3(0.3, 0.4, 0.5) * std::cos(theta) * glm::dvec3(0.9, 0.8, 0.7);
  for (const char* mode : {"flat", "gouraud", "phong"}) {
    const Image im = test::render_raycast(test::scene_from_toml(plane_scene(mode, mat, light)));
    for (const glm::vec3& p : im.pixels)
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(p[c], expected[c], 1e-6) << mode;
  }
}

TEST(Illumination, SpecularPeakWhereReflectionMeetsTheEye) {
  // N = +z, L at θ from N; the point whose view direction is R = 2(N·L)N − L (or, for Blinn,
  // whose half vector is N) gets the full ks.
  const double theta = 0.4;
  const glm::vec3 N(0, 0, 1), L(std::sin(theta), 0, std::cos(theta));
  const glm::vec3 R = 2.f * glm::dot(N, L) * N - L;
  const glm::vec3 P = -R * float(5.0 / std::cos(theta));  // V = −P/|P| = R
  Material m;
  m.ka = glm::vec3(0.1f);
  m.kd = glm::vec3(0.5f, 0.4f, 0.3f);
  m.ks = glm::vec3(0.6f);
  m.ns = 40.f;
  for (SpecularModel model : {SpecularModel::Phong, SpecularModel::Blinn}) {
    Lighting l;
    l.ambient = glm::vec3(0.5f);
    l.specular = model;
    l.lights = {Light{true, {}, L, glm::vec3(1.f), {1, 0, 0}}};
    const glm::vec3 I = illuminate(m, l, P, N);
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(I[c], 0.05 + m.kd[c] * std::cos(theta) + 0.6, 2e-6) << int(model);
  }
}

TEST(Illumination, RenderedHighlightPeaksAtThePredictedPixel) {
  // With the light at θ in the xz-plane, the highlight sits where the plane point's view
  // direction is R: x = 5·tan θ, seen at NDC x = tan θ / (tan(fov/2)·aspect).
  const double theta = 8.0 * kPi / 180.0;
  const std::string light = fmt::format(
      "[[lights]]\ntype = \"directional\"\ndirection = [{:.17g}, 0, {:.17g}]\nintensity = [1, 1, "
      "1]",
      -std::sin(theta), -std::cos(theta));
  for (const char* spec : {"phong", "blinn"}) {
    const Image im = test::render_raycast(test::scene_from_toml(plane_scene(
        "phong", "ka = [0, 0, 0]\nkd = [0, 0, 0]\nks = [1, 1, 1]\nns = 200", light, spec)));
    int best = 0;
    for (int i = 0; i < int(im.pixels.size()); ++i)
      if (im.pixels[i].x > im.pixels[best].x) best = i;
    const double ndc_x = std::tan(theta) / std::tan(15.0 * kPi / 180.0);
    const double px = (ndc_x + 1.0) * 0.5 * im.width;
    EXPECT_NEAR(best % im.width + 0.5, px, 1.0) << spec;
    EXPECT_EQ(best / im.width, 32) << spec;
    EXPECT_LE(im.pixels[best].x, 1.0 + 1e-6) << spec;
    EXPECT_GT(im.pixels[best].x, 0.95) << spec;
  }
}

TEST(Illumination, PointLightAttenuation) {
  // Light at the eye: on the axis d = 5, N·L = 1 and R = V; f = 1/(1 + 0.1·5 + 0.02·25) = 1/2.
  const std::string mat =
      "ka = [0.5, 0.5, 0.5]\nkd = [0.3, 0.4, 0.5]\nks = [0.2, 0.2, 0.2]\nns = 7";
  const auto centre = [&](const std::string& attenuation) {
    const std::string light =
        "[[lights]]\ntype = \"point\"\nposition = [0, 0, 5]\nintensity = [1, 1, 1]\n"
        "attenuation = " +
        attenuation;
    return test::render_raycast(test::scene_from_toml(plane_scene("phong", mat, light))).at(32, 32);
  };
  const glm::vec3 half = centre("[1, 0.1, 0.02]");
  const glm::vec3 clamped = centre("[0.5, 0, 0]");  // 1/0.5 = 2 is clamped to 1
  const glm::dvec3 ambient = glm::dvec3(0.5) * glm::dvec3(0.2, 0.3, 0.4);
  const glm::dvec3 direct = glm::dvec3(0.3, 0.4, 0.5) + glm::dvec3(0.2);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(half[c], ambient[c] + 0.5 * direct[c], 1e-6);
    EXPECT_NEAR(clamped[c], ambient[c] + direct[c], 1e-6);
  }
}

TEST(Illumination, LightBehindTheSurfaceGivesAmbientOnly) {
  Material m;
  Lighting l;
  l.ambient = glm::vec3(0.25f);
  l.lights = {Light{true, {}, glm::vec3(0, 0, -1), glm::vec3(1.f), {1, 0, 0}}};
  const glm::vec3 I = illuminate(m, l, glm::vec3(0, 0, -5), glm::vec3(0, 0, 1));
  for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(I[c], m.ka[c] * 0.25f);
}

// A miss is the background, bit for bit, in every mode with a light that casts shadows, whatever
// its lanes hold: NaN barycentrics, depth and visibility (the shading core selects the
// background; a miss's term scaled by 0 was NaN once).
TEST(Illumination, AMissIsTheBackgroundWhateverItsLanesHold) {
  for (const char* mode : {"flat", "gouraud", "phong"}) {
    SCOPED_TRACE(mode);
    SceneFile s = test::scene_from_toml(plane_scene(mode, "kd = [0.5, 0.5, 0.5]", R"(
[[lights]]
type = "point"
position = [1, 2, 3]
shadows = true
)"));
    s.scene.image.background = glm::vec3(0.25f, 0.5f, 0.75f);
    const PreparedScene ps = prepare(s);
    const Tile tile{0, 0, 8, 8};
    SampleBuffer buffer;
    buffer.resize(64, false, 1);
    TileHits hits = buffer.hits();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (std::size_t i = 0; i < 64; ++i) {
      // Every other sample hits triangle 0 in its middle; the rest are misses full of NaN.
      const bool hit = i % 2 == 0;
      hits.set(i, hit ? Hit{0, 0.25f, 0.25f, 5.f} : Hit{kMiss, nan, nan, nan});
      hits.visibility(0)[i] = hit ? 1.f : nan;
    }
    TileColours out = buffer.colours();
    shade_samples(ps, tile, hits, out);
    for (std::size_t i = 0; i < 64; ++i) {
      const glm::vec3 c(out.r[i], out.g[i], out.b[i]);
      if (i % 2 == 0) {
        EXPECT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z)) << i;
      } else {
        EXPECT_EQ(c, s.scene.image.background) << i;
      }
    }
  }
}

}  // namespace
}  // namespace shadelab
