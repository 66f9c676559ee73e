#include "shading/texture_lanes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "shadelab/prepare.h"
#include "shadelab/texture.h"

namespace shadelab::detail {

namespace {

// b0 · c0 + b1 · c1 + b2 · c2, a value at a triangle's corners blended by barycentrics, fused
// (Texture::mul_add) as in a lane loop.
inline float blend_corners(float b0, float b1, float b2, float c0, float c1, float c2) {
  return Texture::mul_add(b2, c2, Texture::mul_add(b1, c1, b0 * c0));
}

// The texel a hit sees: its triangle's corner texture coordinates blended by its barycentrics
// (perspective-correct as the cores give them, or screen-linear with --interp screen).
glm::vec3 texel_at(const PreparedScene& ps, std::uint32_t prim, float b1, float b2, int texture) {
  const glm::vec2* uv = ps.corner_uv.data() + 3 * std::size_t(prim);
  const float b0 = 1.f - b1 - b2;
  return ps.textures[std::size_t(texture)]->sample(blend_corners(b0, b1, b2, uv[0].x, uv[1].x, uv[2].x),
                                                   blend_corners(b0, b1, b2, uv[0].y, uv[1].y, uv[2].y));
}

// Whether the lane loops below may index a triangle's corners by int (9 floats a triangle), as
// GCC gathers with int indices.
bool int_indices_reach(const PreparedScene& ps) {
  return ps.triangles.size() <= std::size_t(std::numeric_limits<int>::max() / 9);
}

// The texture the block's textured lanes share (−1: no lane is textured; −2: they use two or
// more, or the lane loops' int indices, 9 a triangle, could not reach every triangle) and which
// lanes it textures (1) or not (0); `specular`: whether a textured lane's material has a
// highlight (ks ≠ 0; without one its specular layers hold zeros).
int block_texture(const PreparedScene& ps, const TileHits& hits, std::size_t first, int* textured,
                  bool* specular = nullptr) {
  int shared = int_indices_reach(ps) ? -1 : -2;
  bool any_ks = false;
  for (int i = 0; i < kLanes; ++i) {
    const std::uint32_t p = hits.prim[first + i];
    const Material* m = p == kMiss ? nullptr : &ps.materials[ps.material_of[p]];
    const int texture = m ? m->texture : -1;
    textured[i] = texture >= 0;
    if (texture < 0) continue;
    any_ks = any_ks || m->ks != glm::vec3(0.f);
    if (shared != -2) shared = shared == -1 || shared == texture ? texture : -2;
  }
  if (specular) *specular = any_ks;
  return shared;
}

// Texture::sample of each lane's texel (texel_at's texture coordinates), in lane loops that
// vectorise: the same floats, the same operations in the same order. Lanes not textured read
// triangle 0's texel at (0, 0) and are not used.
template <class Fetch>
void blend_texels(const Texture& t, const int (&at)[4][kLanes], const float* ax, const float* ay,
                  Fetch fetch, float* tr, float* tg, float* tb) {
  const int grey = t.channels == 1 ? 0 : 1;  // a grey texel's channels are its one
#pragma omp simd
  for (int i = 0; i < kLanes; ++i) {
    const auto channel = [&](int c) {
      const float t00 = fetch(at[0][i] + c), t10 = fetch(at[1][i] + c), t01 = fetch(at[2][i] + c),
                  t11 = fetch(at[3][i] + c);
      return Texture::blend(ax[i], ay[i], t00, t10, t01, t11);
    };
    tr[i] = channel(0), tg[i] = channel(grey), tb[i] = channel(2 * grey);
  }
}

void texels_of_lanes(const PreparedScene& ps, const TileHits& hits, std::size_t first,
                     const int* textured, const Texture& t, float* tr, float* tg, float* tb) {
  alignas(64) int at[4][kLanes];
  alignas(64) float ax[kLanes], ay[kLanes];
  const float* corner_uv = &ps.corner_uv.data()->x;
  const int width = t.width, channels = t.channels;
#pragma omp simd
  for (int i = 0; i < kLanes; ++i) {
    const std::uint32_t p = hits.prim[first + i] & (0u - std::uint32_t(textured[i]));
    const float b1 = hits.b1[first + i], b2 = hits.b2[first + i];
    const int q = 6 * int(p);  // the triangle's three (u, v); int: GCC gathers with it
    // texel_at, then Texture::sample's neighbours and weights.
    const float b0 = 1.f - b1 - b2;
    const float u = blend_corners(b0, b1, b2, corner_uv[q], corner_uv[q + 2], corner_uv[q + 4]);
    const float v = blend_corners(b0, b1, b2, corner_uv[q + 1], corner_uv[q + 3], corner_uv[q + 5]);
    // A lane not textured (a miss's barycentrics may be any bits) samples (0, 0): no float
    // outside int's range reaches footprint's conversions.
    const Texture::Footprint f = t.footprint(textured[i] ? u : 0.f, textured[i] ? v : 0.f);
    ax[i] = f.ax, ay[i] = f.ay;
    at[0][i] = (f.y0 * width + f.x0) * channels, at[1][i] = (f.y0 * width + f.x1) * channels;
    at[2][i] = (f.y1 * width + f.x0) * channels, at[3][i] = (f.y1 * width + f.x1) * channels;
  }
  if (!t.codes8.empty()) {
    const std::uint8_t* codes = t.codes8.data();
    const float* decode = t.decode;
    blend_texels(t, at, ax, ay, [&](int k) { return decode[codes[k]]; }, tr, tg, tb);
  } else if (!t.codes16.empty()) {
    const std::uint16_t* codes = t.codes16.data();
    const float* decode = t.decode;
    blend_texels(t, at, ax, ay, [&](int k) { return decode[codes[k]]; }, tr, tg, tb);
  } else {
    const float* values = t.values.data();
    blend_texels(t, at, ax, ay, [&](int k) { return values[k]; }, tr, tg, tb);
  }
}

// Each textured lane's texel (tr, tg, tb): the lane loops where the lanes share one texture
// (`shared`, block_texture's), lane by lane where they do not.
void block_texels(const PreparedScene& ps, const TileHits& hits, std::size_t first,
                  const int* textured, int shared, float* tr, float* tg, float* tb) {
  if (shared >= 0)
    return texels_of_lanes(ps, hits, first, textured, *ps.textures[std::size_t(shared)], tr, tg, tb);
  for (int i = 0; i < kLanes; ++i) {
    if (!textured[i]) continue;
    const std::uint32_t p = hits.prim[first + i];
    const glm::vec3 t = texel_at(ps, p, hits.b1[first + i], hits.b2[first + i],
                                 ps.materials[ps.material_of[p]].texture);
    tr[i] = t.x, tg[i] = t.y, tb[i] = t.z;
  }
}

// The textured lanes' specular (sr, sg, sb): per face or blended from the corners, plus each
// shadowing light's share scaled by the lane's visibility of it.
void textured_specular(const PreparedScene& ps, const TileHits& hits, std::size_t first,
                       const int* textured, bool per_corner, float (&sr)[kLanes],
                       float (&sg)[kLanes], float (&sb)[kLanes]) {
  // The loops' choices made outside them (a loop with a branch does not vectorise): corners
  // or faces, int or size_t indices, the first layer or one added to it.
  const auto add_layer = [&](const std::vector<glm::vec3>& layer, const float* visible,
                             auto index, auto corners) {
    using Index = decltype(index);
    const float* v = &layer.data()->x;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) {
      const std::uint32_t p = hits.prim[first + i] & (0u - std::uint32_t(textured[i]));
      const float b1 = hits.b1[first + i], b2 = hits.b2[first + i];
      float x, y, z;
      if constexpr (decltype(corners)::value) {
        const Index c = 9 * Index(p);  // the triangle's three corners
        const float b0 = 1.f - b1 - b2;
        x = blend_corners(b0, b1, b2, v[c], v[c + 3], v[c + 6]);
        y = blend_corners(b0, b1, b2, v[c + 1], v[c + 4], v[c + 7]);
        z = blend_corners(b0, b1, b2, v[c + 2], v[c + 5], v[c + 8]);
      } else {
        const Index c = 3 * Index(p);
        x = v[c], y = v[c + 1], z = v[c + 2];
      }
      if (visible)
        sr[i] += visible[i] * x, sg[i] += visible[i] * y, sb[i] += visible[i] * z;
      else
        sr[i] = x, sg[i] = y, sb[i] = z;
    }
  };
  const auto add_layers = [&](auto index, auto corners) {
    add_layer(corners ? ps.cache.corner_specular : ps.cache.face_specular, nullptr, index, corners);
    for (std::size_t l = 0; hits.shadow && l < ps.cache.shadow_specular.size(); ++l)
      add_layer(ps.cache.shadow_specular[l], hits.visibility(int(l)) + first, index, corners);
  };
  const auto with_indices = [&](auto corners) {
    if (int_indices_reach(ps))
      add_layers(int(0), corners);
    else
      add_layers(std::size_t(0), corners);
  };
  if (per_corner)
    with_indices(std::true_type{});
  else
    with_indices(std::false_type{});
}

}  // namespace

// Textured materials in Phong: each textured lane's texel replaces its ka and kd, so the block's
// materials become per lane. Untextured blocks pass through as they are.
const Material* texture_materials(const PreparedScene& ps, const TileHits& hits, std::size_t first,
                                  const Material* single, MaterialLanes& M) {
  if (ps.textures.empty() || (single && single->texture < 0)) return single;
  int textured[kLanes];
  const int shared = block_texture(ps, hits, first, textured);
  alignas(64) float tr[kLanes], tg[kLanes], tb[kLanes];
  block_texels(ps, hits, first, textured, shared, tr, tg, tb);
  for (int i = 0; i < kLanes; ++i) {
    if (single) {
      const Material& m = *single;
      M.kar[i] = m.ka.x, M.kag[i] = m.ka.y, M.kab[i] = m.ka.z;
      M.kdr[i] = m.kd.x, M.kdg[i] = m.kd.y, M.kdb[i] = m.kd.z;
      M.ksr[i] = m.ks.x, M.ksg[i] = m.ks.y, M.ksb[i] = m.ks.z;
      M.ns[i] = m.ns;
    }
    if (!textured[i]) continue;
    M.kar[i] = M.kdr[i] = tr[i], M.kag[i] = M.kdg[i] = tg[i], M.kab[i] = M.kdb[i] = tb[i];
  }
  return nullptr;
}

// Textured materials in flat and Gouraud: a textured lane's colour (the model with ka = kd = 1,
// no specular) becomes texel · colour + its specular — per face, or blended from the corners.
void texture_colours(const PreparedScene& ps, const TileHits& hits, std::size_t first,
                     bool per_corner, float* r, float* g, float* b) {
  if (ps.textures.empty()) return;
  int textured[kLanes];
  bool specular = false;
  const int shared = block_texture(ps, hits, first, textured, &specular);
  if (shared == -1) return;
  alignas(64) float tr[kLanes], tg[kLanes], tb[kLanes];
  block_texels(ps, hits, first, textured, shared, tr, tg, tb);
  alignas(64) float sr[kLanes], sg[kLanes], sb[kLanes];
  if (specular) {
    textured_specular(ps, hits, first, textured, per_corner, sr, sg, sb);
  } else {  // r = t · r + 0, as the zeros of the layers would give it
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) sr[i] = sg[i] = sb[i] = 0.f;
  }
#pragma omp simd
  for (int i = 0; i < kLanes; ++i)
    if (textured[i])
      r[i] = tr[i] * r[i] + sr[i], g[i] = tg[i] * g[i] + sg[i], b[i] = tb[i] * b[i] + sb[i];
}

}  // namespace shadelab::detail
