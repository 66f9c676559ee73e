// The shading core: the Phong illumination model of the course notes, and the one function every
// core hands its hits to. No core shades by itself; this header includes no core.
//
//   I = ka·Ia + Σ_l f_l · I_l · ( kd·max(N·L, 0) + [N·L > 0] · ks·max(R·V, 0)^ns )
//   R = 2(N·L)N − L  (specular "phong"),  or  max(N·H, 0)^ns, H = normalize(L + V)  ("blinn")
//   f_l = min(1, 1/(c0 + c1·d + c2·d²)) for a point light at distance d; 1 for a directional one
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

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
  // O: the point shaded (P, camera-relative) lifted off the flat triangle onto the surface its
  // corner normals describe (Phong, and Gouraud with shadows); P where there are none (flat).
  alignas(64) float ox[kLanes], oy[kLanes], oz[kLanes];
  alignas(64) float gx[kLanes], gy[kLanes], gz[kLanes];  // unit geometric normal (front)
  alignas(64) float scale[kLanes];                        // max(|O.x|, |O.y|, |O.z|)
  // Phong: the interpolated normal on the side seen (not unit). Where it faces away from a
  // light, the light adds nothing whatever the sample sees of it: no ray need be traced.
  alignas(64) float sx[kLanes], sy[kLanes], sz[kLanes];
  bool phong = false;
  alignas(64) std::uint32_t prim[kLanes];                 // kMiss: no hit

  // The direction from lane i's origin O towards `light` (a point light's: the vector to it).
  glm::vec3 towards(int i, const Light& light) const {
    return light.directional ? light.to_light : light.position - glm::vec3(ox[i], oy[i], oz[i]);
  }
  // Every lane's occlusion ray towards `light`, in arrays of kLanes (Embree's packet layout):
  // the origin is O moved off the surface, along the geometric normal to the light's side, by
  // kShadowOffset·scale; the direction is the vector to a point light (the ray ends at t = 1)
  // or a directional light's. One loop that vectorises.
  void rays(const Light& light, float* org_x, float* org_y, float* org_z, float* dir_x,
            float* dir_y, float* dir_z) const;
};
// Which lanes of block S need their visibility of `light`: those that hit where the light can
// add something — in Phong, where the lane's shading normal faces it; in flat and Gouraud, on a
// triangle whose layer of it (its face or corner colours) is not all zero. Elsewhere the
// sample's visibility of the light cannot matter.
void shadow_matters(const PreparedScene& ps, const ShadowLanes& S, const Light& light,
                    int* matters);

// Fills `out` for the block; false when the block has no hit (nothing is filled).
bool shadow_lanes(const PreparedScene& ps, const Tile& tile, const TileHits& hits,
                  std::size_t first, ShadowLanes& out);

// The walk every triangle core's shadow_tile makes: for each block of the tile's samples with
// a hit, and each light that casts shadows, block(S, light, visible, matters) with the block's
// lanes, the light's visibility array at the block, and which lanes' visibility can matter
// (shadow_matters; the others are left lit). The core fills the rest. `lit(prim)`: true where
// the core knows that every lane of the block whose triangles are prim[0 … kLanes) is lit by
// every light (no caster reaches them); such a block is left lit without its lanes.
template <class Block, class Lit>
void for_each_shadow_block(const PreparedScene& ps, const Tile& tile, TileHits& hits,
                           Block&& block, Lit&& lit) {
  ShadowLanes S;
  int matters[kLanes];  // 0 or 1 (int: the lane loops that read it vectorise)
  const std::size_t n = tile.pixels() * std::size_t(ps.spp);
  for (std::size_t first = 0; first < n; first += kLanes) {
    if (lit(hits.prim + first)) {
      for (const Light& light : ps.lighting.lights)
        if (light.shadows) std::fill_n(hits.visibility(light.shadow_index) + first, kLanes, 1.f);
      continue;
    }
    if (!shadow_lanes(ps, tile, hits, first, S)) continue;
    for (const Light& light : ps.lighting.lights) {
      if (!light.shadows) continue;
      float* visible = hits.visibility(light.shadow_index) + first;
      shadow_matters(ps, S, light, matters);
      for (int i = 0; i < kLanes; ++i) visible[i] = 1.f;
      block(S, light, visible, matters);
    }
  }
}
template <class Block>
void for_each_shadow_block(const PreparedScene& ps, const Tile& tile, TileHits& hits,
                           Block&& block) {
  for_each_shadow_block(ps, tile, hits, std::forward<Block>(block),
                        [](const std::uint32_t*) { return false; });
}

// The colour of one hit seen through image point (px, py) (in pixels), as shade_samples gives
// it: for tests and tools.
glm::vec3 shade_hit(const PreparedScene& ps, const Hit& hit, glm::vec2 image_point);

}  // namespace shadelab
