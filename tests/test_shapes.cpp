// Generated shapes: sizes, exact normals, and the teapot's collapsed patch edges.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "shadelab/shapes.h"

namespace shadelab {
namespace {

// Every edge of a closed, consistently wound mesh is used once in each direction.
bool closed_and_oriented(const Mesh& m) {
  std::map<std::pair<unsigned, unsigned>, int> edges;
  for (const glm::uvec3& t : m.triangles)
    for (int j = 0; j < 3; ++j) ++edges[{t[j], t[(j + 1) % 3]}];
  for (const auto& [e, n] : edges)
    if (n != 1 || edges.count({e.second, e.first}) == 0) return false;
  return true;
}

TEST(Shapes, SphereIsClosedWithExactNormals) {
  const Mesh m = make_sphere(2.0, 12, 24);
  EXPECT_EQ(m.triangle_count(), 2u * 24 * 11);
  EXPECT_EQ(m.positions.size(), 2u + 11 * 24);
  EXPECT_TRUE(closed_and_oriented(m));
  for (std::size_t i = 0; i < m.normals.size(); ++i)
    EXPECT_NEAR(glm::length(m.normals[i]), 1.0, 1e-6);
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j) {
      const glm::vec3 p = m.positions[m.triangles[t][j]], n = m.normals[m.normal_corner(t)[j]];
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(n[k], p[k] / 2.0, 1e-6);
    }
}

TEST(Shapes, TorusCubeAndTerrainHaveTheirSizes) {
  EXPECT_TRUE(closed_and_oriented(make_torus(1, 0.3, 16, 8)));
  EXPECT_EQ(make_torus(1, 0.3, 16, 8).triangle_count(), 256u);
  const Mesh cube = make_cube(1.0);
  EXPECT_EQ(cube.triangle_count(), 12u);
  EXPECT_EQ(cube.positions.size(), 8u);
  EXPECT_TRUE(closed_and_oriented(cube));
  const Mesh plane = make_plane(4, 3);
  EXPECT_EQ(plane.triangle_count(), 18u);
  const Mesh terrain = make_terrain(10, 4, 0.5, 42);
  EXPECT_EQ(terrain.positions.size(), 17u * 17);
  EXPECT_EQ(terrain.triangle_count(), 2u * 16 * 16);
  EXPECT_TRUE(terrain.normals.empty());
  // The same seed gives the same terrain; another seed another.
  EXPECT_EQ(make_terrain(10, 4, 0.5, 42).positions, terrain.positions);
  EXPECT_NE(make_terrain(10, 4, 0.5, 43).positions, terrain.positions);
}

TEST(Shapes, TeapotPatchesAreThirtyTwoAndOutward) {
  ASSERT_EQ(teapot_patches().size(), 32u);
  const Mesh m = make_teapot(6);
  // Front faces agree with the exact normals (orient_to_normals), and those point outward: the
  // body patches' normals point away from the y axis at mid-height.
  const BezierPatch& body = teapot_patches()[4];
  const glm::dvec3 p = body.eval(0.5, 0.5), n = body.normal(0.5, 0.5);
  EXPECT_GT(glm::dot(glm::dvec3(p.x, 0, p.z), n), 0.0);
  EXPECT_GT(m.triangle_count(), 32u * 6 * 6);
  // Every triangle's winding (its face normal) agrees with the exact normals at its corners.
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const glm::uvec3 tri = m.triangles[t], nc = m.normal_corner(t);
    const glm::dvec3 a(m.positions[tri.x]), b(m.positions[tri.y]), c(m.positions[tri.z]);
    const glm::dvec3 exact =
        glm::dvec3(m.normals[nc.x]) + glm::dvec3(m.normals[nc.y]) + glm::dvec3(m.normals[nc.z]);
    EXPECT_GT(glm::dot(glm::cross(b - a, c - a), exact), 0.0) << "triangle " << t;
  }
}

TEST(Shapes, TeapotNormalsAtCollapsedEdgesAreTheirLimits) {
  // The lid's top and the bottom's centre collapse a row of control points to one point: there
  // Su × Sv = 0. The normal given there must be finite, unit, and the limit of the normals
  // from inside the patch.
  int collapsed = 0;
  for (const BezierPatch& patch : teapot_patches())
    for (double u : {0.0, 1.0})
      for (double v : {0.0, 0.3, 0.77, 1.0}) {
        for (int swap = 0; swap < 2; ++swap) {
          const double a = swap ? v : u, b = swap ? u : v;
          const glm::dvec3 n = patch.normal(a, b);
          ASSERT_TRUE(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z));
          EXPECT_NEAR(glm::length(n), 1.0, 1e-12);
          const double step = 1e-5;
          const double ia = a + (a < 0.5 ? step : -step), ib = b + (b < 0.5 ? step : -step);
          const glm::dvec3 inside = patch.normal(ia, ib);
          EXPECT_GT(glm::dot(n, inside), 1.0 - 1e-6)
              << "patch normal jumps at (" << a << ", " << b << ")";
        }
      }
  // The lid's knob top and the bottom's centre are where the limit is needed: count them.
  for (const BezierPatch& patch : teapot_patches())
    for (int edge = 0; edge < 4; ++edge) {
      const int i0 = edge == 0 ? 0 : edge == 1 ? 12 : 0, step = edge < 2 ? 1 : 4;
      const int start = edge == 3 ? 3 : i0;
      bool same = true;
      for (int k = 1; k < 4; ++k) same = same && patch.p[start + k * step] == patch.p[start];
      collapsed += same;
    }
  EXPECT_GE(collapsed, 8);  // 4 lid patches and 4 bottom patches
  // The lid's highest point and the bottom's centre lie on the y axis, where the teapot is
  // smooth: every patch meeting there must give the axis itself as the normal.
  int on_axis = 0;
  for (const BezierPatch& patch : teapot_patches())
    for (double u : {0.0, 1.0})
      for (double v : {0.0, 1.0}) {
        const glm::dvec3 p = patch.eval(u, v);
        if (std::hypot(p.x, p.z) > 1e-12) continue;
        const glm::dvec3 n = patch.normal(u, v);
        EXPECT_NEAR(std::abs(n.y), 1.0, 1e-9) << "at (" << p.x << ", " << p.y << ", " << p.z << ")";
        EXPECT_EQ(n.y > 0, p.y > 1.0) << "up at the lid, down at the bottom";
        ++on_axis;
      }
  EXPECT_GE(on_axis, 8);
}

}  // namespace
}  // namespace shadelab
