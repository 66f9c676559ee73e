// Numerical stability: the hard cases of the shading core and both cores, each against a
// computed expectation.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "shadelab/names.h"
#include "shading/shading.h"
#include "util.h"

namespace shadelab {
namespace {

Lighting one_directional(glm::vec3 to_light, SpecularModel s = SpecularModel::Phong) {
  Lighting l;
  l.ambient = glm::vec3(0.2f);
  l.specular = s;
  l.lights = {Light{true, {}, glm::normalize(to_light), glm::vec3(1.f), {1, 0, 0}}};
  return l;
}

bool finite(const Image& im) {
  for (const glm::vec3& p : im.pixels)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  return true;
}

TEST(Numerics, CancellingNormalsOnAThinFoldStayFinite) {
  // A thin fold seen face-on: a strip whose vertex normals alternate between +z and −z (the
  // normals of a fold's two sides), so that the interpolated normal cancels exactly halfway
  // across every triangle. Finite everywhere, the face normal there, both cores alike.
  Mesh m;
  const int n = 8;
  for (int i = 0; i <= n; ++i) {
    const float x = -1.f + 2.f * i / n;
    m.positions.push_back({x, -0.6f, 0.f});
    m.positions.push_back({x, 0.6f, 0.f});
    m.normals.push_back({0, 0, i % 2 ? -1.f : 1.f});
    m.normals.push_back({0, 0, i % 2 ? -1.f : 1.f});
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    m.triangles.push_back({2 * i, 2 * i + 2, 2 * i + 3});
    m.triangles.push_back({2 * i, 2 * i + 3, 2 * i + 1});
  }
  m.normal_corners = m.triangles;
  for (ShadingMode mode : {ShadingMode::Gouraud, ShadingMode::Phong}) {
    SceneFile s = test::scene_from_toml(R"(
[camera]
eye = [0, 0, 3]
look_at = [0, 0, 0]
[image]
width = 128
height = 64
[[lights]]
position = [0.5, 0.5, 3]
)");
    s.render.shading = mode;
    s.scene.objects.push_back(test::object_from(m, NormalSource::File));
    const test::CoreComparison r = test::compare_cores(s);
    EXPECT_TRUE(finite(r.raycast.image)) << name_of(mode);
    EXPECT_TRUE(finite(r.scanline.image)) << name_of(mode);
    EXPECT_TRUE(r.passes()) << name_of(mode) << " max " << r.metrics.max_error;
  }
  // Where the normal cancels exactly, the colour is the model with the face normal.
  SceneFile s =
      test::scene_from_toml("[[lights]]\nposition = [0.5, 0.5, 3]\n[camera]\neye = [0, 0, 3]\n");
  s.scene.objects.push_back(test::object_from(m, NormalSource::File));
  const PreparedScene ps = prepare(s);
  const glm::uvec3 t = ps.triangles[0];
  const glm::vec3 P = 0.5f * (ps.positions[t.x] + ps.positions[t.y]);
  // Halfway from vertex 0 (+z) to vertex 2 (−z), seen through the image point P projects to.
  const Hit h{0, 0.5f, 0.f, glm::dot(P, ps.camera.forward)};
  const glm::vec3 got = shade_hit(ps, h, ps.camera.image_point(P));
  const glm::vec3 want =
      illuminate(ps.materials[ps.material_of[0]], ps.lighting, P, face_normal(ps, 0));
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 1e-6);
}

TEST(Numerics, ExtremeExponentsAndTheExactPeak) {
  Material m;
  m.ka = glm::vec3(0.f);
  m.kd = glm::vec3(0.f);
  m.ks = glm::vec3(1.f);
  const glm::vec3 N(0, 0, 1);
  const double theta = 0.3;
  const glm::vec3 L(std::sin(theta), 0, std::cos(theta));
  const Lighting l = one_directional(L);
  const glm::vec3 R = 2.f * glm::dot(N, L) * N - L;
  // At R = V exactly, cos^ns = 1 for every ns: no overflow at 10⁴.
  for (float ns : {0.f, 1.f, 80.f, 1e4f}) {
    m.ns = ns;
    EXPECT_NEAR(illuminate(m, l, -R * 5.f, N).x, 1.0, 2e-6) << ns;
  }
  // ns = 0: max(R·V, 0)^0 = 1 wherever N·L > 0, even where R·V < 0.
  m.ns = 0.f;
  const glm::vec3 P_away(-5.f, 0.f, -0.5f);  // V = (5, 0, 0.5)/|…|: R·V < 0 < N·L
  ASSERT_LT(glm::dot(R, -glm::normalize(P_away)), 0.f);
  EXPECT_FLOAT_EQ(illuminate(m, l, P_away, N).x, 1.f);
  // ns = 10⁴ off the peak: the formula's value, and never a denormal (they are flushed).
  m.ns = 1e4f;
  for (double c : {0.9999999, 0.99999, 0.9999, 0.999, 0.99, 0.9, 0.5}) {
    // V at angle acos(c) from R, in the plane of R and y.
    const glm::dvec3 Rd(R), y(0, 1, 0);
    const glm::dvec3 V =
        c * Rd + std::sqrt(1 - c * c) * glm::normalize(glm::cross(Rd, glm::cross(y, Rd)));
    const float got = illuminate(m, l, -glm::vec3(V) * 5.f, N).x;
    const double cos_rv =
        glm::dot(2.0 * glm::dot(glm::dvec3(N), glm::dvec3(L)) * glm::dvec3(N) - glm::dvec3(L),
                 glm::dvec3(glm::vec3(V)));
    const double want = std::pow(cos_rv, 1e4);
    EXPECT_TRUE(got == 0.f || got >= FLT_MIN) << "denormal at cos " << c;
    if (want >= FLT_MIN) {
      EXPECT_NEAR(got, want, 2e-3 * want + 1e-7) << c;
    } else {
      EXPECT_LE(got, FLT_MIN);
    }
  }
}

TEST(Numerics, GrazingLightGivesNoNegativeLightAndIsContinuous) {
  Material m;
  m.ka = glm::vec3(0.1f);
  m.kd = glm::vec3(0.7f);
  m.ks = glm::vec3(0.5f);
  m.ns = 20.f;
  const glm::vec3 N(0, 0, 1), P(0.3f, 0.2f, -5.f);
  float last = -1.f;
  const double floor_value = 0.1 * 0.2;
  for (int i = -200; i <= 200; ++i) {
    const double angle = M_PI / 2 + i * 1e-9;  // N·L within ±2e-7 of 0
    const Lighting l = one_directional(glm::vec3(std::sin(angle), 0, std::cos(angle)));
    const float I = illuminate(m, l, P, N).x;
    EXPECT_GE(I, floor_value - 1e-7);
    // A step of 1e-9 rad in the angle moves the light by at most kd·1e-9 (+ the specular term,
    // which is ~0 this far from its peak): no jump at the terminator.
    if (last >= 0.f) {
      EXPECT_LT(std::abs(I - last), 1e-6);
    }
    last = I;
  }
}

TEST(Numerics, ShadingNormalBehindTheViewerFollowsOneRuleInBothCores) {
  // Ng faces the eye but the vertex normals lean so far that Ns·V < 0 over part of each face.
  // The rule (docs/DESIGN.md): the side is the face's (Ng·V); within it Ns is used as
  // interpolated, so the colour is continuous across the shared edge. Both cores apply it.
  SceneFile s = test::scene_from_toml(R"(
[camera]
eye = [0, 0, 3]
look_at = [0, 0, 0]
[image]
width = 120
height = 90
[render]
shading = "phong"
[[lights]]
type = "directional"
direction = [0.2, 0.3, -1]
)");
  Mesh m;
  m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  const glm::vec3 lean = glm::normalize(glm::vec3(0.2f, 0.f, -1.f));  // points away from the eye
  m.normals = {glm::normalize(glm::vec3(-0.3f, 0, 1)), lean,
               glm::normalize(glm::vec3(0.4f, 0.3f, 1)), lean};
  m.normal_corners = m.triangles;
  s.scene.objects.push_back(test::object_from(m, NormalSource::File));
  const test::CoreComparison r = test::compare_cores(s);
  EXPECT_TRUE(r.passes());
  EXPECT_TRUE(finite(r.raycast.image));
  // Continuous across the shared diagonal: a pixel pair straddling it differs by no more than
  // the interpolation's own gradient. (Inside a face the formula itself jumps where N·L
  // crosses 0: [N·L > 0] switches the specular term off. That is the model, not the edge.)
  double worst_step = 0;
  int pairs = 0;
  const auto prim = [&](int x, int y) { return r.scanline.prims[std::size_t(y) * 120 + x]; };
  for (int y = 0; y < 90; ++y)
    for (int x = 1; x < 120; ++x)
      if (prim(x, y) != Hit::kMiss && prim(x - 1, y) != Hit::kMiss &&
          prim(x, y) != prim(x - 1, y)) {
        worst_step = std::max(worst_step, double(std::abs(r.scanline.image.at(x, y).x -
                                                          r.scanline.image.at(x - 1, y).x)));
        ++pairs;
      }
  EXPECT_GT(pairs, 40);
  EXPECT_LT(worst_step, 0.05);
}

// The teapot and its camera (and light) moved by `offset` along (1, 1, 1).
SceneFile offset_teapot(double offset, double scale = 1.0) {
  SceneFile s = test::scene_from_toml(R"(
[image]
width = 160
height = 100
[render]
shading = "phong"
[[lights]]
type = "directional"
direction = [-0.4, -1, -0.6]
[[lights]]
position = [2, 3, 2]
[[objects]]
shape = "teapot"
tessellation = 8
scale = 0.5
)");
  s.scene.camera.eye = (glm::dvec3(2.2, 1.8, 3.0) * scale) + offset;
  s.scene.camera.look_at = (glm::dvec3(0.0, 0.6, 0.0) * scale) + offset;
  s.scene.lights[1].position = s.scene.lights[1].position * scale + offset;
  s.scene.objects[0].transform.scale = glm::dvec3(0.5 * scale);
  s.scene.objects[0].transform.translate = glm::dvec3(offset);
  return s;
}

// The largest difference in 8-bit sRGB codes between two images.
int max_code_difference(const Image& a, const Image& b) {
  int worst = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c)
      worst = std::max(
          worst, std::abs(int(encode_srgb8(a.pixels[i][c])) - int(encode_srgb8(b.pixels[i][c]))));
  return worst;
}

// docs/testing.md's table: every offset up to 10⁷, in both cores, the image at the origin's codes.
TEST(Numerics, DistanceFromTheOriginLosesNothingUpTo1e7) {
  const test::CoreComparison origin = test::compare_cores(offset_teapot(0.0));
  for (double offset : {1e4, 1e5, 1e6, 1e7}) {
    const test::CoreComparison far = test::compare_cores(offset_teapot(offset));
    EXPECT_EQ(max_code_difference(origin.raycast.image, far.raycast.image), 0) << offset;
    EXPECT_EQ(max_code_difference(origin.scanline.image, far.scanline.image), 0) << offset;
  }
}

TEST(Numerics, ScaleDoesNotChangeTheImage) {
  // Lights without distance attenuation, so that the scene's look does not depend on its size.
  const test::CoreComparison unit = test::compare_cores(offset_teapot(0.0, 1.0));
  for (double scale : {1e-6, 1e6}) {
    const test::CoreComparison scaled = test::compare_cores(offset_teapot(0.0, scale));
    EXPECT_LE(max_code_difference(unit.raycast.image, scaled.raycast.image), 1) << scale;
    EXPECT_LE(max_code_difference(unit.scanline.image, scaled.scanline.image), 1) << scale;
    EXPECT_TRUE(scaled.passes()) << scale;
  }
}

TEST(Numerics, NearlyCoincidentPlanesResolveToTheNearerInBoth) {
  // Two parallel planes 1e-3 apart at distance 100, near = 1e-4: the nearer one everywhere.
  SceneFile s = test::scene_from_toml(R"(
[camera]
eye = [0, 0, 100]
look_at = [0, 0, 0]
fov_y = 20
near = 1e-4
[image]
width = 160
height = 120
[render]
shading = "flat"
[materials.near]
ka = [1, 0, 0]
kd = [0, 0, 0]
ks = [0, 0, 0]
[materials.far]
ka = [0, 0, 1]
kd = [0, 0, 0]
ks = [0, 0, 0]
[[objects]]
shape = "plane"
size = 200
subdivisions = 7
rotate = [90, 0, 0]
material = "far"
[[objects]]
shape = "plane"
size = 200
subdivisions = 5
rotate = [90, 0, 0]
translate = [0, 0, 0.001]
material = "near"
)");
  const test::CoreComparison r = test::compare_cores(s);
  for (const Image* im : {&r.raycast.image, &r.scanline.image})
    for (const glm::vec3& p : im->pixels) ASSERT_EQ(p, glm::vec3(0.1f, 0.f, 0.f));
}

TEST(Numerics, FloatShadingAgainstDoubleIsBounded) {
  // The shading core in float against a double transcription of the same formula, over random
  // points, normals, lights and materials (both specular models, point and directional).
  std::mt19937 rng(2026);
  double worst_abs = 0, worst_rel = 0;
  int clamped = 0;  // cases whose point light's attenuation the model clamps to 1
  for (int i = 0; i < 50000; ++i) {
    const test::ShadingCase k =
        test::random_shading_case(rng, 200.f, i % 2 ? SpecularModel::Phong : SpecularModel::Blinn);
    const Light& point = k.lighting.lights[0];
    const double d = glm::length(glm::dvec3(point.position) - glm::dvec3(k.P));
    const glm::dvec3 a(point.attenuation);
    clamped += a.x + a.y * d + a.z * d * d < 1.0;
    const glm::vec3 got = illuminate(k.material, k.lighting, k.P, k.N);
    const glm::dvec3 want =
        test::reference_illuminate(k.material, k.lighting, glm::dvec3(k.P), glm::dvec3(k.N));
    for (int c = 0; c < 3; ++c) {
      const double e = std::abs(double(got[c]) - want[c]);
      worst_abs = std::max(worst_abs, e);
      worst_rel = std::max(worst_rel, e / std::max(want[c], 1e-3));
    }
  }
  std::printf("float vs double: max abs error %.3g, max relative error %.3g\n", worst_abs,
              worst_rel);
  RecordProperty("max_abs_error", std::to_string(worst_abs));
  // cos^ns multiplies the rounding of R·V (a few ulp of 1) by up to ns = 200: ~1e-5.
  EXPECT_LT(worst_abs, 1e-4);
  EXPECT_LT(worst_rel, 1e-4);  // against max(value, 10⁻³)
  EXPECT_GT(clamped, 5000);    // the clamp is exercised, both ways
  EXPECT_LT(clamped, 45000);
}

}  // namespace
}  // namespace shadelab
