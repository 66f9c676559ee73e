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

TEST(Transform, MatrixIsTranslateRotateScale) {
  TransformDesc t{{1, 2, 3}, {10, 20, 30}, {2, 3, 4}};
  expect_near(object_to_world(t), translation(t.translate) * rotation_z(30) * rotation_y(20) *
                                      rotation_x(10) * scaling(t.scale));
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
