// The shading core's textures over a block (texture_lanes.cpp): a textured lane's texel replaces
// its material's ka and kd, in lane loops that vectorise where the block's lanes share one
// texture. Shared with shading.cpp, which calls them from its modes.
#pragma once

#include <cstddef>

#include "shadelab/material.h"
#include "shading/lanes.h"
#include "tile/hits.h"

namespace shadelab {
struct PreparedScene;
}

namespace shadelab::detail {

// A block's materials: one for the whole block (the common case, taken as it is), or one a lane.
struct MaterialLanes {
  alignas(64) float kar[kLanes], kag[kLanes], kab[kLanes], kdr[kLanes], kdg[kLanes], kdb[kLanes];
  alignas(64) float ksr[kLanes], ksg[kLanes], ksb[kLanes], ns[kLanes];
};

inline bool has_specular(const Material& m) {
  return m.ks.x != 0.f || m.ks.y != 0.f || m.ks.z != 0.f;
}

// Textured materials in Phong: each textured lane's texel replaces its ka and kd, so the block's
// materials become per lane (in M, and nullptr is returned). Untextured blocks pass `single`
// through as it is.
const Material* texture_materials(const PreparedScene& ps, const TileHits& hits, std::size_t first,
                                  const Material* single, MaterialLanes& M);

// Textured materials in flat and Gouraud: a textured lane's colour (r, g, b: the model with
// ka = kd = 1, no specular) becomes texel · colour + its specular — per face, or blended from
// the corners (per_corner).
void texture_colours(const PreparedScene& ps, const TileHits& hits, std::size_t first,
                     bool per_corner, float* r, float* g, float* b);

}  // namespace shadelab::detail
