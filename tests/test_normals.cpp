// Vertex normals: the notes' averaging rule, its weightings, the crease angle, the fallback.
#include <gtest/gtest.h>

#include <cmath>

#include "shadelab/mesh.h"
#include "shadelab/normals.h"
#include "shadelab/shapes.h"
#include "util.h"

namespace shadelab {
namespace {

glm::dvec3 face_normal_of(const Mesh& m, std::size_t t) {
  const glm::uvec3 tri = m.triangles[t];
  const glm::dvec3 a(m.positions[tri.x]), b(m.positions[tri.y]), c(m.positions[tri.z]);
  return glm::normalize(glm::cross(b - a, c - a));
}

// The corner normal of a vertex at position p (the first corner found there).
glm::vec3 normal_at(const Mesh& m, const CornerNormals& cn, glm::vec3 p) {
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j)
      if (m.positions[m.triangles[t][j]] == p) return cn.normals[cn.corners[t][j]];
  ADD_FAILURE() << "no vertex there";
  return {};
}

TEST(VertexNormals, CubeCornerAveragesToTheDiagonal) {
  // Each face is a quad cut in two; the notes' rule counts each polygon once, so every corner
  // averages three axis normals whatever the diagonal.
  const Mesh cube = make_cube(2.0);
  for (NormalSource w : {NormalSource::Average, NormalSource::Angle}) {
    const CornerNormals cn =
        smooth_normals(cube.positions, cube.triangles, cube.polygons, w, 180.0);
    for (int i = 0; i < 8; ++i) {
      const glm::vec3 p(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
      const glm::vec3 n = normal_at(cube, cn, p);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(n[k], p[k] / std::sqrt(3.0), 1e-6) << "corner " << i;
    }
  }
}

TEST(VertexNormals, AveragingTrianglesInsteadOfPolygonsWouldTilt) {
  // The same cube with each triangle its own polygon: corners on a face's diagonal count that
  // face twice, so the plain average leaves the diagonal. This is why polygons are tracked.
  const Mesh cube = make_cube(2.0);
  const CornerNormals cn =
      smooth_normals(cube.positions, cube.triangles, {}, NormalSource::Average, 180.0);
  int tilted = 0;
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 p(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
    if (std::abs(glm::dot(normal_at(cube, cn, p), p / std::sqrt(3.f)) - 1.f) > 1e-4f) ++tilted;
  }
  EXPECT_GT(tilted, 0);
}

TEST(VertexNormals, AreaWeightingFavoursTheLargerFace) {
  // Vertex shared by a big and a small triangle at right angles.
  const std::vector<glm::vec3> p = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 1}};
  const std::vector<glm::uvec3> t = {{0, 1, 2}, {0, 2, 3}};  // normals +z (area 50) and +x (area 5)
  const CornerNormals cn = smooth_normals(p, t, {}, NormalSource::Area, 180.0);
  const glm::vec3 n = cn.normals[cn.corners[0][0]];
  const glm::vec3 want = glm::normalize(glm::vec3(5, 0, 50));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(n[k], want[k], 1e-6);
}

TEST(VertexNormals, CreaseAngleKeepsFandiskEdgesSharp) {
  const Mesh m = load_mesh(test::source_dir() / "scenes/models/fandisk.off");
  // A corner whose normal leans more than 30° from its own face's normal has been smoothed
  // across an edge: fandisk's creases are 90°, its smooth parts bend a few degrees per face.
  const auto leaning = [&](double crease) {
    const CornerNormals cn =
        smooth_normals(m.positions, m.triangles, m.polygons, NormalSource::Average, crease);
    int count = 0;
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
      for (int j = 0; j < 3; ++j)
        if (glm::dot(glm::dvec3(cn.normals[cn.corners[t][j]]), face_normal_of(m, t)) <
            std::cos(30.0 * M_PI / 180.0))
          ++count;
    return count;
  };
  EXPECT_EQ(leaning(40.0), 0);
  EXPECT_GT(leaning(180.0), 500);  // smeared without the crease
}

TEST(VertexNormals, CancellingSumFallsBackToTheFaceNormal) {
  // Two faces on the same three vertices, wound oppositely: every vertex sum is exactly zero.
  const std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<glm::uvec3> t = {{0, 1, 2}, {0, 2, 1}};
  for (NormalSource w : {NormalSource::Average, NormalSource::Area, NormalSource::Angle})
    for (double crease : {180.0, 45.0}) {
      const CornerNormals cn = smooth_normals(p, t, {}, w, crease);
      for (int j = 0; j < 3; ++j) {
        const glm::vec3 a = cn.normals[cn.corners[0][j]], b = cn.normals[cn.corners[1][j]];
        EXPECT_EQ(a, glm::vec3(0, 0, 1));
        EXPECT_EQ(b, glm::vec3(0, 0, -1));
      }
    }
}

TEST(VertexNormals, ZeroFileNormalFallsBackToTheFaceNormal) {
  const std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const CornerNormals cn =
      given_normals(p, {{0, 1, 2}}, {{0, 0, 2}, {0, 0, 0}, {1, 0, 0}}, {{0, 1, 2}});
  EXPECT_EQ(cn.normals[cn.corners[0][0]], glm::vec3(0, 0, 1));  // normalised
  EXPECT_EQ(cn.normals[cn.corners[0][1]], glm::vec3(0, 0, 1));  // zero → face normal
  EXPECT_EQ(cn.normals[cn.corners[0][2]], glm::vec3(1, 0, 0));
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The notes' plain average weights each polygon 1, whatever its size: a vertex shared by a big
// face facing +z (area 50) and a small one facing +x (area 0.005) gets (1, 0, 1)/√2 — area
// weighting would give nearly +z, angle weighting (90° and 90° here) the same as the average.
TEST(VertexNormals, TheAverageCountsFacesOfUnequalAreaAlike) {
  const std::vector<glm::vec3> p = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0.1f, 0}, {0, 0, -0.1f}};
  // (0, 1, 2) in z = 0, normal +z; (0, 4, 3) in x = 0, normal +x ((−z) × y).
  const std::vector<glm::uvec3> t = {{0, 1, 2}, {0, 4, 3}};
  const CornerNormals average = smooth_normals(p, t, {}, NormalSource::Average, 180.0);
  const glm::vec3 n = average.normals[average.corners[0][0]];
  EXPECT_NEAR(n.x, 1.0 / std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(n.y, 0.0, 1e-6);
  EXPECT_NEAR(n.z, 1.0 / std::sqrt(2.0), 1e-6);
  const CornerNormals area = smooth_normals(p, t, {}, NormalSource::Area, 180.0);
  const glm::vec3 a = area.normals[area.corners[0][0]];
  EXPECT_NEAR(a.z, 1.0, 1e-7);  // 50 : 0.005
  EXPECT_NEAR(a.x, 0.005 / 50.0, 1e-6);
}

}  // namespace
}  // namespace shadelab
