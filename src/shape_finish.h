// Inside the library: the last steps every generated shape (shapes.cpp, teapot.cpp) shares.
#pragma once

#include "shadelab/mesh.h"

namespace shadelab {

// Weld, orient the triangles to the exact normals, drop the cells that collapsed (the sphere's
// poles, the teapot's collapsed rows).
Mesh finish_shape(Mesh m);

}  // namespace shadelab
