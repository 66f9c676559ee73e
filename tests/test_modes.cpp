// Flat, Gouraud and Phong as docs/DESIGN.md's table states them, pixel by pixel, against a
// double-precision reference computed from the pixel's own ray.
#include <gtest/gtest.h>

#include <cmath>

#include "cores/raycast.h"
#include "shading/shading.h"
#include "util.h"

namespace shadelab {
namespace {

// One tilted triangle with three different file normals, lit by a point and a directional light.
SceneFile triangle_scene(const char* mode) {
  SceneFile s = test::scene_from_toml(std::string(R"(
ambient = [0.1, 0.1, 0.1]
[camera]
eye = [0, 0, 3]
look_at = [0, 0, 0]
fov_y = 60
[image]
width = 96
height = 80
[render]
shading = ")") + mode + R"("
[materials.m]
ka = [0.3, 0.3, 0.3]
kd = [0.6, 0.5, 0.4]
ks = [0.5, 0.5, 0.5]
ns = 12
[[lights]]
type = "point"
position = [1, 2, 3]
[[lights]]
type = "directional"
direction = [0.3, -0.2, -1]
intensity = [0.4, 0.4, 0.4]
)");
  Object o;
  o.label = "triangle";
  o.mesh.positions = {{-1, -1, 0}, {1.2f, -0.8f, -0.3f}, {0, 1, 0.4f}};
  o.mesh.triangles = {{0, 1, 2}};
  o.mesh.polygons = {0};
  o.mesh.normals = {glm::normalize(glm::vec3(-0.5f, -0.3f, 1)),
                    glm::normalize(glm::vec3(0.6f, -0.2f, 1)),
                    glm::normalize(glm::vec3(0.1f, 0.7f, 1))};
  o.mesh.normal_corners = {{0, 1, 2}};
  o.normals = NormalSource::File;
  o.material = 0;
  s.scene.objects.push_back(o);
  return s;
}

// Runs `expect(b1, b2, pixel)` for every pixel whose centre is well inside the triangle.
template <class F>
int for_interior_pixels(const PreparedScene& ps, const Image& im, F&& expect) {
  const glm::uvec3 t = ps.triangles[0];
  const glm::dvec3 a(ps.positions[t.x]), b(ps.positions[t.y]), c(ps.positions[t.z]);
  int count = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      double b1, b2;
      if (!test::intersect_pixel(ps.camera, x + 0.5, y + 0.5, a, b, c, b1, b2)) continue;
      if (b1 < 1e-3 || b2 < 1e-3 || b1 + b2 > 1 - 1e-3) continue;
      expect(b1, b2, im.at(x, y));
      ++count;
    }
  return count;
}

TEST(ShadingModes, FlatIsTheModelAtTheCentroidWithTheFaceNormal) {
  const SceneFile s = triangle_scene("flat");
  const PreparedScene ps = prepare(s);
  const Image im = test::render_raycast(s);
  const glm::uvec3 t = ps.triangles[0];
  const glm::dvec3 a(ps.positions[t.x]), b(ps.positions[t.y]), c(ps.positions[t.z]);
  const glm::dvec3 want = test::reference_illuminate(
      ps.materials[0], ps.lighting, (a + b + c) / 3.0, glm::normalize(glm::cross(b - a, c - a)));
  const int n = for_interior_pixels(ps, im, [&](double, double, const glm::vec3& got) {
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(got[k], want[k], 1e-5);
  });
  EXPECT_GT(n, 1000);
  EXPECT_TRUE(ps.vertex_normals.empty()) << "flat shading needs no vertex normals";
}

TEST(ShadingModes, GouraudEqualsTheModelAtVerticesAndInterpolates) {
  const SceneFile s = triangle_scene("gouraud");
  const PreparedScene ps = prepare(s);
  const Image im = test::render_raycast(s);
  const glm::uvec3 t = ps.triangles[0];
  glm::dvec3 vertex[3];
  for (int j = 0; j < 3; ++j) {
    const glm::dvec3 n = glm::normalize(glm::dvec3(s.scene.objects[0].mesh.normals[j]));
    vertex[j] =
        test::reference_illuminate(ps.materials[0], ps.lighting, glm::dvec3(ps.positions[t[j]]), n);
    const glm::vec3 got = ps.cache.corner_colour[j];  // triangle 0, corner j
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], vertex[j][k], 1e-5) << "vertex " << j;
  }
  const int n = for_interior_pixels(ps, im, [&](double b1, double b2, const glm::vec3& got) {
    const glm::dvec3 want = (1 - b1 - b2) * vertex[0] + b1 * vertex[1] + b2 * vertex[2];
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(got[k], want[k], 1e-4);
  });
  EXPECT_GT(n, 1000);
}

TEST(ShadingModes, PhongEqualsTheModelWithTheInterpolatedNormal) {
  const SceneFile s = triangle_scene("phong");
  const PreparedScene ps = prepare(s);
  const Image im = test::render_raycast(s);
  const glm::uvec3 t = ps.triangles[0];
  const glm::dvec3 a(ps.positions[t.x]), b(ps.positions[t.y]), c(ps.positions[t.z]);
  glm::dvec3 nv[3];
  for (int j = 0; j < 3; ++j)
    nv[j] = glm::normalize(glm::dvec3(s.scene.objects[0].mesh.normals[j]));
  const int n = for_interior_pixels(ps, im, [&](double b1, double b2, const glm::vec3& got) {
    const double b0 = 1 - b1 - b2;
    const glm::dvec3 P = b0 * a + b1 * b + b2 * c;
    const glm::dvec3 N = glm::normalize(b0 * nv[0] + b1 * nv[1] + b2 * nv[2]);
    const glm::dvec3 want = test::reference_illuminate(ps.materials[0], ps.lighting, P, N);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(got[k], want[k], 2e-4);
  });
  EXPECT_GT(n, 1000);
  EXPECT_TRUE(ps.cache.corner_colour.empty()) << "Phong shading evaluates no vertex colours";
}

TEST(ShadingModes, CancellingNormalsFallBackToTheFaceNormal) {
  // Opposite vertex normals: halfway along the edge between them they cancel exactly.
  SceneFile s = triangle_scene("phong");
  Mesh& m = s.scene.objects[0].mesh;
  m.normals = {glm::vec3(0, 0, 1), glm::vec3(0, 0, -1), glm::vec3(0, 0, 1)};
  const PreparedScene ps = prepare(s);
  const glm::uvec3 t = ps.triangles[0];
  const glm::vec3 P = 0.5f * (ps.positions[t.x] + ps.positions[t.y]);
  // b0 = b1 = 0.5: (0,0,1)/2 + (0,0,−1)/2 = 0; seen through the image point P projects to.
  const Hit h{0, 0.5f, 0.f, glm::dot(P, ps.camera.forward)};
  const glm::vec3 got = shade_hit(ps, h, ps.camera.image_point(P));
  const glm::vec3 fn = face_normal(ps, 0);
  const glm::vec3 want = illuminate(ps.materials[0], ps.lighting, P, fn);
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(std::isfinite(got[k]));
    EXPECT_NEAR(got[k], want[k], 1e-5);
  }
  for (const glm::vec3& p : test::render_raycast(s).pixels)
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(std::isfinite(p[k]));
}

TEST(ShadingModes, TwoSidedLightsTheBackWithTheNegatedNormal) {
  // Seen from behind, a two-sided face is the mirror image of its front: the same colours as
  // the scene seen from the front with the geometry and lights mirrored through its plane.
  for (const char* mode : {"flat", "gouraud", "phong"}) {
    SceneFile front = triangle_scene(mode);
    SceneFile back = triangle_scene(mode);
    // Reverse the triangle's winding and negate its normals: the eye now sees its back.
    Mesh& mesh = back.scene.objects[0].mesh;
    mesh.triangles = {{0, 2, 1}};
    mesh.normal_corners = {{0, 2, 1}};
    for (auto& n : mesh.normals) n = -n;
    const Image a = test::render_raycast(front), b = test::render_raycast(back);
    EXPECT_LT(compare_images(a, b, 1e-5).max_error, 1e-5) << mode;
    back.render.two_sided = false;
    const Image one = test::render_raycast(back);
    double diff = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
      diff = std::max(diff, double(std::abs(a.pixels[i].y - one.pixels[i].y)));
    EXPECT_GT(diff, 0.05) << mode << ": one-sided must not light the back like the front";
  }
}

}  // namespace
}  // namespace shadelab
