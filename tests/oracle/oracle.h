// An oracle renderer that shares no code with src/: scalar, double precision, brute force (every
// sample against every triangle), written from docs/DESIGN.md's conventions and formulas. It is
// given the Scene the scene reader makes (its types alone: scene.h and the headers it brings) and
// computes everything else itself — the camera's rays and sample positions, Möller–Trumbore hits,
// the notes' vertex normals, the Phong model with attenuation and two-sided lighting, flat,
// Gouraud and Phong shading, bilinear texture lookup and the box filter — so that a bug in the
// stages both cores share (prepare, the shading core, the camera, resolve) shows as a difference
// from it.
//
// Supported: meshes with File/Exact or Average/Area/Angle normals (each polygon counted once, a
// crease angle), scene and file materials, base-colour textures given as linear values
// (Texture::values), any transform (mirroring included). Not: analytic shapes' true surfaces
// (the reference core's business), morphs, animation.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "shadelab/scene.h"

namespace shadelab::oracle {

struct Image {
  int width = 0, height = 0;
  std::vector<glm::dvec3> pixels;  // linear RGB, row 0 at the top
  // Per pixel, how many of its samples lie within `edge_eps` (barycentric) of a triangle's edge,
  // or see two surfaces at depths within a relative `edge_eps` of each other: where two renderers
  // may rightly see different triangles.
  std::vector<int> ambiguous;
};

// The scene as its file's render options ask: their mode, specular term, sidedness and spp.
Image render(const SceneFile& file, double edge_eps = 1e-4);

// An object's placement, M = T · Rz · Ry · Rx · S (angles in degrees), as the oracle computes it.
glm::dmat4 model_matrix(const TransformDesc& transform);

}  // namespace shadelab::oracle
