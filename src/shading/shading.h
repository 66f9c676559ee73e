// The shading core: the Phong illumination model of the course notes, and the one function both
// cores hand their hits to. Neither core shades by itself; this header includes neither core.
//
//   I = ka·Ia + Σ_l f_l · I_l · ( kd·max(N·L, 0) + [N·L > 0] · ks·max(R·V, 0)^ns )
//   R = 2(N·L)N − L  (specular "phong"),  or  max(N·H, 0)^ns, H = normalize(L + V)  ("blinn")
//   f_l = min(1, 1/(c0 + c1·d + c2·d²)) for a point light at distance d; 1 for a directional one
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/lighting.h"
#include "shadelab/material.h"
#include "tile/hits.h"
#include "tile/tiles.h"

namespace shadelab {

// The model at camera-relative point P (the eye is the origin, so V = −P/|P|) with unit normal N.
glm::vec3 illuminate(const Material& m, const Lighting& lighting, const glm::vec3& P,
                     const glm::vec3& N);

struct PreparedScene;  // prepare.h

// The unit geometric normal of triangle `prim` (counter-clockwise front).
glm::vec3 face_normal(const PreparedScene& ps, std::uint32_t prim);

// Colours for every sample of a tile's hits (tiles.h layout): the one shading path of every
// core. Triangle hits are shaded by ps.mode — Phong at the point the hit's depth gives along the
// sample's ray — and surface hits (hits.point set) by the model at their point and normal.
// Misses get the background.
void shade_samples(const PreparedScene& ps, const Tile& tile, const TileHits& hits,
                   TileColours& out);

// The colour of one hit seen through image point (px, py) (in pixels), as shade_samples gives
// it: for tests and tools.
glm::vec3 shade_hit(const PreparedScene& ps, const Hit& hit, glm::vec2 image_point);

}  // namespace shadelab
