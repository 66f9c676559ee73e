#include <gtest/gtest.h>

#include "shadelab/transform.h"

namespace shadelab {
namespace {

void expect_near(const glm::dmat4& a, const glm::dmat4& b) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(a[c][r], b[c][r], 1e-12) << c << "," << r;
}

TEST(Transform, TranslationsAdd) {
  const glm::dvec3 a(1.5, -2, 3), b(-0.25, 7, 1e4);
  expect_near(translation(a) * translation(b), translation(a + b));
}

TEST(Transform, ScalingsCommute) {
  const glm::dvec3 a(2, 3, 0.5), b(-1, 0.1, 4);
  expect_near(scaling(a) * scaling(b), scaling(b) * scaling(a));
  expect_near(scaling(a) * scaling(b), scaling(a * b));
}

TEST(Transform, RotationOrderIsXThenYThenZ) {
  TransformDesc t;
  t.rotate_deg = {90, 90, 0};
  // Rx(90) takes y to z; Ry(90) then takes z to x. (The other order would give z.)
  const glm::dvec4 p = object_to_world(t) * glm::dvec4(0, 1, 0, 1);
  EXPECT_NEAR(p.x, 1, 1e-12);
  EXPECT_NEAR(p.y, 0, 1e-12);
  EXPECT_NEAR(p.z, 0, 1e-12);
  t.rotate_deg = {0, 0, 90};  // Rz(90) takes x to y: right-handed
  const glm::dvec4 q = object_to_world(t) * glm::dvec4(1, 0, 0, 1);
  EXPECT_NEAR(q.y, 1, 1e-12);
}

// M = T · Rz · Ry · Rx · S against points worked by hand, not against the same product: scale
// (2, 3, 4), then Rx(90): (x, y, z) → (x, −z, y), then Rz(90): (x, y, z) → (−y, x, z), then
// translate (1, 2, 3). The point (1, 1, 1) scales to (2, 3, 4), turns to (2, −4, 3), then to
// (4, 2, 3), and lands on (5, 4, 6); any other order lands elsewhere.
TEST(Transform, MatrixIsTranslateRotateScale) {
  const TransformDesc t{{1, 2, 3}, {90, 0, 90}, {2, 3, 4}};
  const glm::dvec4 p = object_to_world(t) * glm::dvec4(1, 1, 1, 1);
  EXPECT_NEAR(p.x, 5, 1e-12);
  EXPECT_NEAR(p.y, 4, 1e-12);
  EXPECT_NEAR(p.z, 6, 1e-12);
  EXPECT_EQ(p.w, 1.0);
  // Ry(90): (x, y, z) → (z, y, −x): (1, 0, 0) with rotate (0, 90, 0) goes to (0, 0, −1).
  const glm::dvec4 q = object_to_world({{0, 0, 0}, {0, 90, 0}, {1, 1, 1}}) * glm::dvec4(1, 0, 0, 1);
  EXPECT_NEAR(q.x, 0, 1e-12);
  EXPECT_NEAR(q.z, -1, 1e-12);
  // Translation applies last: it is not scaled.
  const glm::dvec4 o = object_to_world({{1, 2, 3}, {0, 0, 0}, {10, 10, 10}}) * glm::dvec4(0, 0, 0, 1);
  EXPECT_NEAR(glm::length(glm::dvec3(o) - glm::dvec3(1, 2, 3)), 0, 1e-12);
}

TEST(Transform, NormalsStayPerpendicularUnderNonUniformScale) {
  TransformDesc t{{0, 0, 0}, {15, -40, 70}, {3, 0.2, 1.7}};
  const glm::dmat4 m = object_to_world(t);
  const glm::dmat3 nm = normal_matrix(m);
  const glm::dvec3 n = glm::normalize(glm::dvec3(1, 1, 0.3));
  const glm::dvec3 tangent1 = glm::normalize(glm::cross(n, glm::dvec3(0, 0, 1)));
  const glm::dvec3 tangent2 = glm::cross(n, tangent1);
  const glm::dvec3 n2 = nm * n;
  EXPECT_NEAR(glm::dot(n2, glm::dmat3(m) * tangent1), 0, 1e-12);
  EXPECT_NEAR(glm::dot(n2, glm::dmat3(m) * tangent2), 0, 1e-12);
  // …where transforming the normal like a point would not keep it perpendicular.
  EXPECT_GT(std::abs(glm::dot(glm::dmat3(m) * n, glm::dmat3(m) * tangent1)), 0.1);
}

}  // namespace
}  // namespace shadelab
