// What the shading core's block loops share (shading.cpp, shadow_lanes.cpp): a lane's triangle
// index, a block's one triangle, and where each lane of a block of a tile's samples looks.
#pragma once

#include <cstddef>

#include "shadelab/camera.h"
#include "tile/hits.h"
#include "tile/tiles.h"

namespace shadelab::detail {

// A lane's triangle as an index every lane can load: a miss (kMiss, −1 as an int) reads triangle
// 0. In this form (not `hit ? p : 0`) GCC keeps the gathers' indices 32-bit: 16-lane gathers.
inline int triangle_or_zero(int p) {
  return p < 0 ? 0 : p;
}

// The one triangle a block's hits all lie on (lanes that miss aside), or −1 when they lie on
// several or the block is all misses. Large triangles make most blocks single-triangle ones:
// their per-triangle data is then loaded once, not gathered per lane.
inline int block_triangle(const int* __restrict prim) {
  int top = -1;
#pragma omp simd reduction(max : top)
  for (int i = 0; i < kLanes; ++i) top = prim[i] > top ? prim[i] : top;
  int others = 0;
#pragma omp simd reduction(| : others)
  for (int i = 0; i < kLanes; ++i) others |= int((prim[i] != top) & (prim[i] != -1));
  return others ? -1 : top;
}

// Where a block's samples look: u and v of each lane's ray (camera.h RayGrid), from where the
// sample sits in its tile (tiles.h). Float arithmetic stands in for the integer divisions, exact
// here: an index i < 2^24 is ½/plane from the nearest multiple of plane.
struct BlockRays {
  alignas(64) float u[kLanes], v[kLanes];
};
void block_rays(const RayGrid& grid, const Tile& tile, int spp, std::size_t first, BlockRays& R);

}  // namespace shadelab::detail
