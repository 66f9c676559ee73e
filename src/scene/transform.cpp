#include "shadelab/transform.h"

#include <cmath>

#define GLM_ENABLE_EXPERIMENTAL  // gtx/euler_angles
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtx/euler_angles.hpp>

namespace shadelab {

namespace {
constexpr double kPi = 3.14159265358979323846;
double radians(double degrees) {
  return degrees * (kPi / 180.0);
}
}  // namespace

glm::dmat4 translation(const glm::dvec3& t) { return glm::translate(glm::dmat4(1.0), t); }

// GLM's rotations about one axis (gtx/euler_angles: cos and sin placed as in the notes), from
// degrees converted with this file's own π/180 (radians, above).
glm::dmat4 rotation_x(double degrees) { return glm::eulerAngleX(radians(degrees)); }
glm::dmat4 rotation_y(double degrees) { return glm::eulerAngleY(radians(degrees)); }
glm::dmat4 rotation_z(double degrees) { return glm::eulerAngleZ(radians(degrees)); }

glm::dmat4 scaling(const glm::dvec3& s) { return glm::scale(glm::dmat4(1.0), s); }

glm::dmat4 object_to_world(const TransformDesc& t) {
  return translation(t.translate) * rotation_z(t.rotate_deg.z) * rotation_y(t.rotate_deg.y) *
         rotation_x(t.rotate_deg.x) * scaling(t.scale);
}

glm::dmat3 normal_matrix(const glm::dmat4& m) {
  return glm::transpose(glm::inverse(glm::dmat3(m)));
}

}  // namespace shadelab
