// Which texels of each face of a shadow map are rendered (ShadowMaps::Face's window): those
// that a point the camera can see may look up and that a caster may cover. A receiver that
// looks up a texel outside its face's window is lit, as it would be by the whole face there.
#pragma once

#include <cstdint>
#include <vector>

#include "cores/shadow_maps.h"

namespace shadelab {

constexpr int kMapTile = 64;  // texels a side of a face's tiles, one bin each

// Sets each face's window (Face::x0, y0, w, h; w = h = 0 where none) of `faces`, per shadowing
// light: round the balls that hold the points the camera can see of each triangle (their
// shadow terminator's lift included) and round the balls of the triangles that cast —
// `casts[l][t]`, every triangle where casts[l] is empty. Every face whole with
// settings.windows false.
// And `reaches[l][t]`: bit f set where triangle t casts for light l and its ball may fall on
// face f (of at most 8): a face's scan need not look at a triangle whose bit is clear. One
// entry a light, empty (every triangle may reach every face) with settings.windows false.
void find_windows(const PreparedScene& ps, const ShadowMapSettings& settings,
                  const std::vector<std::vector<char>>& casts,
                  std::vector<std::vector<ShadowMaps::Face>>& faces, int threads,
                  std::vector<std::vector<std::uint8_t>>& reaches);

// Per triangle, whether a point the camera can see of it may be shadowed by the maps: whether
// its ball's texels (with a lookup's reach) meet a window of some face of some light (`casts`
// as find_windows takes it). Where they do not, every lookup of its points is lit. Empty (every
// triangle may be) where every triangle casts, or with settings.windows false.
std::vector<char> shadowed_triangles(const PreparedScene& ps, const ShadowMapSettings& settings,
                                     const std::vector<std::vector<char>>& casts,
                                     const std::vector<std::vector<ShadowMaps::Face>>& faces,
                                     int threads);

}  // namespace shadelab
