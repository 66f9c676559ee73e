// Object transforms: M = T · Rz · Ry · Rx · S, in double precision. Normals transform by the
// inverse transpose of M's linear part.
#pragma once

#include <glm/glm.hpp>

namespace shadelab {

struct TransformDesc {
  glm::dvec3 translate{0.0};
  glm::dvec3 rotate_deg{0.0};  // about x, then y, then z
  glm::dvec3 scale{1.0};
};

glm::dmat4 translation(const glm::dvec3& t);
glm::dmat4 rotation_x(double degrees);
glm::dmat4 rotation_y(double degrees);
glm::dmat4 rotation_z(double degrees);
glm::dmat4 scaling(const glm::dvec3& s);

// M = T · Rz · Ry · Rx · S.
glm::dmat4 object_to_world(const TransformDesc& t);

// The matrix that carries normals: inverse transpose of the upper 3×3 of m.
glm::dmat3 normal_matrix(const glm::dmat4& m);

}  // namespace shadelab
