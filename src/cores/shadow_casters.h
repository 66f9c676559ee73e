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

// A ball that holds every point from which a sample on triangle t looks its shadow up: the
// triangle, the shadow terminator's lift off it (shadow_lanes.cpp; where the prepared scene has
// corner normals, nothing without), and float's rounding of the points. The lift is
// Σ wᵢ·max(0, −(p − cornerᵢ)·nᵢ) along the nᵢ (Σ wᵢ = 1): at most the largest |(p − cornerᵢ)·nᵢ|,
// and as p − cornerᵢ lies in the triangle's plane, that is at most the longest edge times nᵢ's
// part across the plane.
struct Ball {
  glm::dvec3 c;
  double r;
};
Ball receiver_ball(const PreparedScene& ps, std::size_t t);
// receiver_ball of triangles [first, first + count), count ≤ kBallBlock, lane k the ball of
// triangle first + k: one loop over them that vectorises.
constexpr int kBallBlock = 64;
struct ReceiverBalls {
  alignas(64) double x[kBallBlock], y[kBallBlock], z[kBallBlock], r[kBallBlock];
};
void receiver_balls(const PreparedScene& ps, std::size_t first, int count, ReceiverBalls& out);

// Per triangle, 1 where its points are lit by every shadowing light whatever is traced: for
// each light it is not a caster's (`casts`, as shadow_casters gives it), and no segment from a
// point of its ball (or an occlusion ray's origin, offset off it) to the light meets the ball
// round that light's casters — a model's ground outside the model's shadow; 0 elsewhere.
// Empty where every object casts for some light (nothing would be lit for sure).
std::vector<char> unshadowed_triangles(const PreparedScene& ps,
                                       const std::vector<std::vector<char>>& casts, int threads);

}  // namespace shadelab
