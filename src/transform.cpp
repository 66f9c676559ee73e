#include "shadelab/transform.h"

#include <cmath>

namespace shadelab {

namespace {
constexpr double kPi = 3.14159265358979323846;
double radians(double degrees) {
  return degrees * (kPi / 180.0);
}
}  // namespace

glm::dmat4 translation(const glm::dvec3& t) {
  glm::dmat4 m(1.0);
  m[3] = glm::dvec4(t, 1.0);
  return m;
}

glm::dmat4 rotation_x(double degrees) {
  const double c = std::cos(radians(degrees)), s = std::sin(radians(degrees));
  glm::dmat4 m(1.0);
  m[1][1] = c;
  m[1][2] = s;  // glm is column-major: m[col][row]
  m[2][1] = -s;
  m[2][2] = c;
  return m;
}

glm::dmat4 rotation_y(double degrees) {
  const double c = std::cos(radians(degrees)), s = std::sin(radians(degrees));
  glm::dmat4 m(1.0);
  m[0][0] = c;
  m[0][2] = -s;
  m[2][0] = s;
  m[2][2] = c;
  return m;
}

glm::dmat4 rotation_z(double degrees) {
  const double c = std::cos(radians(degrees)), s = std::sin(radians(degrees));
  glm::dmat4 m(1.0);
  m[0][0] = c;
  m[0][1] = s;
  m[1][0] = -s;
  m[1][1] = c;
  return m;
}

glm::dmat4 scaling(const glm::dvec3& s) {
  glm::dmat4 m(1.0);
  m[0][0] = s.x;
  m[1][1] = s.y;
  m[2][2] = s.z;
  return m;
}

glm::dmat4 object_to_world(const TransformDesc& t) {
  return translation(t.translate) * rotation_z(t.rotate_deg.z) * rotation_y(t.rotate_deg.y) *
         rotation_x(t.rotate_deg.x) * scaling(t.scale);
}

glm::dmat3 normal_matrix(const glm::dmat4& m) {
  return glm::transpose(glm::inverse(glm::dmat3(m)));
}

}  // namespace shadelab
