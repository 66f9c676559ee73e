// Inside the library: the last steps every generated shape (shapes.cpp, teapot.cpp) shares.
#pragma once

#include "shadelab/mesh.h"

namespace shadelab {

// Weld, orient the triangles to the exact normals, drop the cells that collapsed (the teapot's
// collapsed rows).
Mesh finish_shape(Mesh m);
// The same without welding, for a shape that indexes each point of its grid once (sphere,
// torus, plane, terrain): there is nothing to weld, and welding a 4M-triangle sphere's
// vertices took longer than generating them. Its normals are indexed as its triangles are
// (Mesh::normal_corners empty).
Mesh finish_grid_shape(Mesh m);

}  // namespace shadelab
