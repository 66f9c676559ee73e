// Which objects a shadow map has to hold. Any object may shadow any other and itself, except a
// planar one that nothing lies behind: with the light strictly on one side of its plane and
// every other object's corners on that side or on the plane, no segment from the light to a
// point of the scene crosses the plane before its end — a ground under a model, the walls of a
// room round its light. Such an object shadows nothing: in a map its keys could only shadow
// its own points (acne, where the bias falls short) or points on the plane (where a model
// stands on it, by rounding). The scanline core leaves it out of that light's maps, and a face
// that holds no caster is not rendered at all.
#pragma once

#include <vector>

#include "shadelab/prepare.h"

namespace shadelab {

// Per shadowing light (Light::shadow_index), per object: 1 where it may cast a shadow, 0 where
// it is planar and nothing lies behind it (above). At most kPlanesTested planar objects are
// tested (the first, in the scene's order); the others cast.
constexpr int kPlanesTested = 16;
std::vector<std::vector<char>> shadow_casters(const PreparedScene& ps);

}  // namespace shadelab
