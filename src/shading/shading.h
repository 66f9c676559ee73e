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
#include "shadelab/prepare.h"
#include "tile/hits.h"
#include "tile/tiles.h"

namespace shadelab {

// The model at camera-relative point P (the eye is the origin, so V = −P/|P|) with unit normal N;
// with `visible`, the point's visibility of each shadowing light (by Light::shadow_index) scales
// that light's term.
glm::vec3 illuminate(const Material& m, const Lighting& lighting, const glm::vec3& P,
                     const glm::vec3& N, const float* visible = nullptr);

struct PreparedScene;  // prepare.h

// The unit geometric normal of triangle `prim` (counter-clockwise front).
glm::vec3 face_normal(const PreparedScene& ps, std::uint32_t prim);

// Colours for every sample of a tile's hits (tiles.h layout): the one shading path of every
// core. Triangle hits are shaded by ps.mode — Phong at the point the hit's depth gives along the
// sample's ray — and surface hits (hits.point set) by the model at their point and normal.
// Misses get the background.
void shade_samples(const PreparedScene& ps, const Tile& tile, const TileHits& hits,
                   TileColours& out);

// Where a block of kLanes samples [first, first + kLanes) of a tile's triangle hits lies, and
// where its occlusion rays leave from — the same for every core, so that each tests the point
// the shading core shades.
struct ShadowLanes {
  // How far an occlusion ray's origin is moved off the surface, along the geometric normal to
  // the light's side, relative to the origin's largest coordinate: some 100 times what float
  // costs the point (its depth and ray each round once or twice).
  static constexpr float kShadowOffset = 1.0f / 65536;
  alignas(64) float px[kLanes], py[kLanes], pz[kLanes];  // P, camera-relative
  // O: P lifted off the flat triangle onto the surface its corner normals describe (Phong, and
  // Gouraud with shadows); P where there are none (flat).
  alignas(64) float ox[kLanes], oy[kLanes], oz[kLanes];
  alignas(64) float gx[kLanes], gy[kLanes], gz[kLanes];  // unit geometric normal (front)
  alignas(64) float scale[kLanes];                        // max(|O.x|, |O.y|, |O.z|)
  // Phong: the interpolated normal on the side seen (not unit). Where it faces away from a
  // light, the light adds nothing whatever the sample sees of it: no ray need be traced.
  alignas(64) float sx[kLanes], sy[kLanes], sz[kLanes];
  bool phong = false;
  alignas(64) std::uint32_t prim[kLanes];                 // kMiss: no hit

  // The origin of an occlusion ray from lane i towards direction `towards`: O moved off the
  // surface on that side.
  // The direction from lane i's origin O towards `light` (a point light's: the vector to it).
  glm::vec3 towards(int i, const Light& light) const {
    return light.directional ? light.to_light : light.position - glm::vec3(ox[i], oy[i], oz[i]);
  }
  // Whether lane i's visibility of a light in direction `towards` can matter: it hit, and (Phong)
  // its shading normal faces the light.
  bool needs_ray(int i, const glm::vec3& towards) const {
    return prim[i] != kMiss && (!phong || sx[i] * towards.x + sy[i] * towards.y + sz[i] * towards.z > 0.f);
  }
  glm::vec3 origin(int i, const glm::vec3& towards) const {
    const glm::vec3 g(gx[i], gy[i], gz[i]);
    const float side = glm::dot(g, towards) >= 0.f ? 1.f : -1.f;
    return glm::vec3(ox[i], oy[i], oz[i]) + (side * kShadowOffset * scale[i]) * g;
  }
};
// Whether shadowing light `shadow_index` adds anything to triangle `prim` in flat or Gouraud
// shading, which light ahead (its layer's face or corner colours are not all zero); true in
// Phong, whose samples ShadowLanes::needs_ray judges. Where it adds nothing, the sample's
// visibility of it cannot matter.
bool light_reaches(const PreparedScene& ps, int shadow_index, std::uint32_t prim);

// Fills `out` for the block; false when the block has no hit (nothing is filled).
bool shadow_lanes(const PreparedScene& ps, const Tile& tile, const TileHits& hits,
                  std::size_t first, ShadowLanes& out);

// The walk every triangle core's shadow_tile makes: for each block of the tile's samples with
// a hit, and each light that casts shadows, block(S, light, visible, matters) with the block's
// lanes, the light's visibility array at the block, and which lanes' visibility can matter
// (ShadowLanes::needs_ray and light_reaches; the others are left lit). The core fills the rest.
template <class Block>
void for_each_shadow_block(const PreparedScene& ps, const Tile& tile, TileHits& hits,
                           Block&& block) {
  ShadowLanes S;
  bool matters[kLanes];
  const std::size_t n = tile.pixels() * std::size_t(ps.spp);
  for (std::size_t first = 0; first < n; first += kLanes) {
    if (!shadow_lanes(ps, tile, hits, first, S)) continue;
    for (const Light& light : ps.lighting.lights) {
      if (!light.shadows) continue;
      float* visible = hits.visibility(light.shadow_index) + first;
      for (int i = 0; i < kLanes; ++i) {
        matters[i] = S.needs_ray(i, S.towards(i, light)) &&
                     light_reaches(ps, light.shadow_index, S.prim[i]);
        visible[i] = 1.f;
      }
      block(S, light, visible, matters);
    }
  }
}

// The colour of one hit seen through image point (px, py) (in pixels), as shade_samples gives
// it: for tests and tools.
glm::vec3 shade_hit(const PreparedScene& ps, const Hit& hit, glm::vec2 image_point);

}  // namespace shadelab
