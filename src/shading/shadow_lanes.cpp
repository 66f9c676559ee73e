// Where the shadow rays leave from: each lane's point on its triangle, lifted onto the tangent
// planes of its corners (the shadow terminator) and offset to the light's side, and which lanes
// need a ray at all (shading.h: ShadowLanes, shadow_lanes).
#include "shading/shading.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "shadelab/prepare.h"
#include "shading/lanes.h"
#include "tile/tiles.h"

namespace shadelab {

using detail::block_rays;
using detail::BlockRays;
using detail::block_triangle;
using detail::triangle_or_zero;

namespace {

// shadow_lanes' lane loop, branch-free so that it vectorises: every lane reads its triangle's
// corners (a miss reads triangle 0; its lane is not traced), in the order of operations the
// scalar form had, so that each origin is the same float. kOne: a block on one triangle
// (block_triangle), whose corners every lane reads as the same scalars, loaded once instead of
// gathered (a miss's lane then reads them too; nothing of a miss depends on its triangle).
template <bool kSmooth, bool kPhong, bool kOne>
void shadow_lane_loop(const PreparedScene& ps, const TileHits& hits, std::size_t first,
                      const RayGrid& grid, const BlockRays& R, ShadowLanes& S, int one) {
  const int* __restrict prim = reinterpret_cast<const int*>(hits.prim + first);
  const float* __restrict depth = hits.depth + first;
  const float* __restrict b1s = hits.b1 + first;
  const float* __restrict b2s = hits.b2 + first;
  const int* __restrict corner = reinterpret_cast<const int*>(&ps.triangles[0].x);
  const float* __restrict pos = &ps.positions[0].x;
  const float* __restrict cn = kSmooth ? &ps.cache.corner_normal[0].x : nullptr;
  const float* __restrict sign = kSmooth ? ps.cache.face_sign.data() : nullptr;
#pragma omp simd
  for (int i = 0; i < kLanes; ++i) {
    const int p = prim[i];
    const int q = kOne ? one : triangle_or_zero(p);
    // The point the shading core shades: the hit's depth along the sample's ray (loaded in
    // every lane, then chosen: a masked load would not vectorise).
    const float d = depth[i];
    const float t = p != -1 ? d : 0.f;
    const float px = t * ((grid.forward.x + grid.right.x * R.u[i]) + grid.up.x * R.v[i]);
    const float py = t * ((grid.forward.y + grid.right.y * R.u[i]) + grid.up.y * R.v[i]);
    const float pz = t * ((grid.forward.z + grid.right.z * R.u[i]) + grid.up.z * R.v[i]);
    const int ia = 3 * corner[3 * q], ib = 3 * corner[3 * q + 1], ic = 3 * corner[3 * q + 2];
    const float ax = pos[ia], ay = pos[ia + 1], az = pos[ia + 2];
    const float bx = pos[ib], by = pos[ib + 1], bz = pos[ib + 2];
    const float cx = pos[ic], cy = pos[ic + 1], cz = pos[ic + 2];
    // The geometric normal, in float: it only picks the side and the direction of the offset.
    // Divided, not multiplied by 1/len: a sliver's 1/len overflows, and 0·∞ is not a number.
    const float ux = bx - ax, uy = by - ay, uz = bz - az, vx = cx - ax, vy = cy - ay, vz = cz - az;
    const float nx = uy * vz - vy * uz, ny = uz * vx - vz * ux, nz = ux * vy - vx * uy;
    const float len = std::sqrt(nx * nx + ny * ny + nz * nz);
    // A miss (or a degenerate triangle) gets the normal (0, 0, 1) and the origin 0.
    const float l = ((p != -1) & (len > 0.f)) ? len : 0.f;
    float ox = px, oy = py, oz = pz;
    if constexpr (kSmooth) {
      // The shadow terminator: a coarse triangle lies inside the smooth surface its corner
      // normals describe, so that a point its interpolated normal lights can be shadowed by its
      // own neighbours. Lifted as Hanika does ("Hacking the shadow terminator", Ray Tracing
      // Gems II): onto the tangent planes of the corners it lies below, blended by the
      // barycentrics; a point above them (a concave corner) is not moved.
      // The corner normals of the surface as it is seen: turned to the eye's side (−1 for a face
      // seen from behind with two-sided lighting, as the shading turns them), so that a mesh
      // wound inside out is lifted outwards too, not left on its flat triangles (×1 is exact).
      const float side = sign[q];
      const float w1 = b1s[i], w2 = b2s[i], w0 = (1.f - w1) - w2;
      const int c = 9 * q;  // int indices: 32-bit gathers
      const float n0x = cn[c] * side, n0y = cn[c + 1] * side, n0z = cn[c + 2] * side;
      const float n1x = cn[c + 3] * side, n1y = cn[c + 4] * side, n1z = cn[c + 5] * side;
      const float n2x = cn[c + 6] * side, n2y = cn[c + 7] * side, n2z = cn[c + 8] * side;
      const float d0 = std::min(0.f, ((px - ax) * n0x + (py - ay) * n0y) + (pz - az) * n0z);
      const float d1 = std::min(0.f, ((px - bx) * n1x + (py - by) * n1y) + (pz - bz) * n1z);
      const float d2 = std::min(0.f, ((px - cx) * n2x + (py - cy) * n2y) + (pz - cz) * n2z);
      const float k0 = w0 * d0, k1 = w1 * d1, k2 = w2 * d2;
      ox = ((ox - k0 * n0x) - k1 * n1x) - k2 * n2x;
      oy = ((oy - k0 * n0y) - k1 * n1y) - k2 * n2y;
      oz = ((oz - k0 * n0z) - k1 * n1z) - k2 * n2z;
      if constexpr (kPhong) {  // the shading normal, which only shadow_matters reads
        S.sx[i] = ((w0 * cn[c] + w1 * cn[c + 3]) + w2 * cn[c + 6]) * side;
        S.sy[i] = ((w0 * cn[c + 1] + w1 * cn[c + 4]) + w2 * cn[c + 7]) * side;
        S.sz[i] = ((w0 * cn[c + 2] + w1 * cn[c + 5]) + w2 * cn[c + 8]) * side;
      }
    }
    S.prim[i] = std::uint32_t(p);
    S.ox[i] = p != -1 ? ox : 0.f, S.oy[i] = p != -1 ? oy : 0.f, S.oz[i] = p != -1 ? oz : 0.f;
    S.gx[i] = l > 0.f ? nx / l : 0.f;
    S.gy[i] = l > 0.f ? ny / l : 0.f;
    S.gz[i] = l > 0.f ? nz / l : 1.f;
    const float m = std::max(std::abs(ox), std::abs(oy));
    S.scale[i] = p != -1 ? std::max(m, std::abs(oz)) : 0.f;
  }
}

}  // namespace

void ShadowLanes::rays(const Light& light, float* __restrict org_x, float* __restrict org_y,
                       float* __restrict org_z, float* __restrict dir_x, float* __restrict dir_y,
                       float* __restrict dir_z) const {
  // towards − at·O: the vector to a point light (at = 1), a directional light's (at = 0).
  const float at = light.directional ? 0.f : 1.f;
  const glm::vec3 l = light.directional ? light.to_light : light.position;
#pragma omp simd
  for (int i = 0; i < kLanes; ++i) {
    const float tx = l.x - at * ox[i], ty = l.y - at * oy[i], tz = l.z - at * oz[i];
    const float side = (gx[i] * tx + gy[i] * ty) + gz[i] * tz >= 0.f ? 1.f : -1.f;
    const float lift = side * kShadowOffset * scale[i];
    const float x = ox[i] + lift * gx[i], y = oy[i] + lift * gy[i], z = oz[i] + lift * gz[i];
    org_x[i] = x, org_y[i] = y, org_z[i] = z;
    dir_x[i] = l.x - at * x, dir_y[i] = l.y - at * y, dir_z[i] = l.z - at * z;
  }
}

void shadow_matters(const PreparedScene& ps, const ShadowLanes& S, const Light& light,
                    int* matters) {
  // Phong: the lane hit, and its shading normal faces the light.
  if (S.phong) {
    const float at = light.directional ? 0.f : 1.f;  // as in ShadowLanes::rays
    const glm::vec3 l = light.directional ? light.to_light : light.position;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) {
      const float tx = l.x - at * S.ox[i], ty = l.y - at * S.oy[i], tz = l.z - at * S.oz[i];
      const float facing = (S.sx[i] * tx + S.sy[i] * ty) + S.sz[i] * tz;
      matters[i] = int(S.prim[i] != kMiss) & int(facing > 0.f);
    }
    return;
  }
  // Flat and Gouraud: the lane hit a triangle whose layer of this light is not all zero
  // (ModeCache::shadow_lit).
  const std::vector<std::vector<char>>& marks = ps.cache.shadow_lit;
  const std::size_t l = std::size_t(light.shadow_index);
  if (l >= marks.size() || marks[l].empty()) {
    std::fill_n(matters, kLanes, 0);
    return;
  }
  const char* lit = marks[l].data();
  for (int i = 0; i < kLanes; ++i) {
    const std::uint32_t p = S.prim[i];
    matters[i] = p != kMiss ? int(lit[p] != 0) : 0;
  }
}

bool shadow_lanes(const PreparedScene& ps, const Tile& tile, const TileHits& hits,
                  std::size_t first, ShadowLanes& S) {
  const std::uint32_t* prim = hits.prim + first;
  int any_hit = 0;
  for (int i = 0; i < kLanes; ++i) any_hit |= int(prim[i] != kMiss);
  if (!any_hit || ps.triangles.empty()) return false;
  const RayGrid grid(ps.camera);
  BlockRays R;
  block_rays(grid, tile, ps.spp, first, R);
  S.phong = ps.mode == ShadingMode::Phong;
  const int one = block_triangle(reinterpret_cast<const int*>(prim));
  const auto loop = [&](auto smooth, auto phong) {
    if (one >= 0)
      shadow_lane_loop<smooth, phong, true>(ps, hits, first, grid, R, S, one);
    else
      shadow_lane_loop<smooth, phong, false>(ps, hits, first, grid, R, S, 0);
  };
  if (S.phong)
    loop(std::true_type{}, std::true_type{});
  else if (!ps.cache.corner_normal.empty())
    loop(std::true_type{}, std::false_type{});
  else
    loop(std::false_type{}, std::false_type{});
  return true;
}

}  // namespace shadelab
