// prepare(scene) → PreparedScene: transforms every object to world space in double precision,
// stores it relative to the eye in float, and computes only what the shading mode needs:
//   flat     face colours (the model once per triangle, at its centroid, face normal)
//   gouraud  vertex normals, then the model once per shading vertex
//   phong    vertex normals
#pragma once

#include "shadelab/scene.h"
#include "shadelab/shading.h"

namespace shadelab {

// Default near distance, as a fraction of the diagonal of the scene's bounds seen from the eye.
constexpr double kNearFraction = 1e-5;

// Uses scene.render (mode, specular, two-sidedness, spp) and scene.image (size, background).
PreparedScene prepare(const Scene& scene);

// The scene's lights relative to the eye, as the shading core takes them.
Lighting make_lighting(const Scene& scene);

}  // namespace shadelab
