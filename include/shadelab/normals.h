// Vertex normals for Gouraud and Phong shading.
//
// The notes' rule: N_v = Σ N_k / |Σ N_k| over the polygons k sharing vertex v (a quad cut into
// two triangles counts once). `area` weights each face by its area, `angle` by its angle at v.
// A crease angle splits a vertex: a corner averages only the faces that bend from its own face
// by at most that angle. A sum that cancels to (near) zero falls back to the face normal.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/mesh.h"

namespace shadelab {

struct CornerNormals {
  std::vector<glm::vec3> normals;   // unit
  std::vector<glm::uvec3> corners;  // per triangle, into normals
};

// Normals computed from the faces. `polygons` gives each triangle's polygon (may be empty: each
// triangle its own). crease_deg >= 180 smooths everything that shares a vertex. `threads`: the
// threads that sum them (0: the default).
CornerNormals smooth_normals(const std::vector<glm::vec3>& positions,
                             const std::vector<glm::uvec3>& triangles,
                             const std::vector<std::uint32_t>& polygons, NormalSource weighting,
                             double crease_deg, int threads = 0);

// Normals given by a file or a shape, already in the triangles' space: normalised; a zero one
// falls back to the face normal of each triangle that uses it.
CornerNormals given_normals(const std::vector<glm::vec3>& positions,
                            const std::vector<glm::uvec3>& triangles,
                            std::vector<glm::vec3> normals, const std::vector<glm::uvec3>& corners);

}  // namespace shadelab
