#include "shading/shading.h"

#include "shadelab/prepare.h"
#include "shading/lanes.h"
#include "shading/model.h"
#include "shading/texture_lanes.h"
#include "tile/tiles.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace shadelab {

namespace {

using model::add_light;
using model::for_light_kind;
using model::illuminate_with;
using model::LaneReflectance;
using model::LaneRgb;
using model::LaneSurface;
using detail::block_rays;
using detail::BlockRays;
using detail::block_triangle;
using detail::has_specular;
using detail::MaterialLanes;
using detail::texture_colours;
using detail::texture_materials;
using detail::triangle_or_zero;

// An interpolated normal shorter than this has cancelled (opposite vertex normals): its
// direction is noise, so the face normal stands in.
constexpr float kMinInterpolatedNormal = 1e-6f;

// Calls block(first) for every block of kLanes samples [first, first + kLanes) with a hit in it;
// a block of background alone (common round an object) gets the background and is not shaded.
// Blocks may compute and write all kLanes lanes: the arrays have room for whole blocks, and the
// lanes past n are misses (shade_samples pads them).
template <class Block>
void for_each_hit_block(const PreparedScene& ps, const TileHits& hits, std::size_t n,
                        TileColours& out, Block&& block) {
  const glm::vec3 bg = ps.background;
  for (std::size_t first = 0; first < n; first += kLanes) {
    const std::uint32_t* prim = hits.prim + first;
    int any_hit = 0;
#pragma omp simd reduction(| : any_hit)
    for (int i = 0; i < kLanes; ++i) any_hit |= int(prim[i] != kMiss);
    if (any_hit) {
      block(first);
      continue;
    }
#pragma omp simd
    for (int i = 0; i < kLanes; ++i)
      out.r[first + i] = bg.x, out.g[first + i] = bg.y, out.b[first + i] = bg.z;
  }
}

// The Phong path works on blocks of kLanes samples: gather, material, model.


// A block's per-corner attribute (9 floats a triangle: three corners' x, y, z), interpolated by
// the lanes' barycentrics: Gouraud's colours, Phong's normals. Every lane reads its triangle (a
// miss reads triangle 0: its result is not used); int indices (prepare() bounds them,
// kMaxTriangles) make 16-lane gathers. A function of its own, with plain pointers: inlined into
// its callers GCC fell back to 8-lane gathers of 64-bit indices.
__attribute__((noinline)) void interpolate_corners(const float* __restrict corner,
                                                   const int* __restrict prim,
                                                   const float* __restrict b1,
                                                   const float* __restrict b2,
                                                   float* __restrict x, float* __restrict y,
                                                   float* __restrict z) {
  if (const int one = block_triangle(prim); one >= 0) {
    // The same arithmetic on the one triangle's corners, loaded once (misses are not shown).
    const float* c = corner + 9 * std::ptrdiff_t(one);
    const float c0x = c[0], c0y = c[1], c0z = c[2], c1x = c[3], c1y = c[4], c1z = c[5],
                c2x = c[6], c2y = c[7], c2z = c[8];
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) {
      const float c1 = b1[i], c2 = b2[i], c0 = 1.f - c1 - c2;
      x[i] = c0 * c0x + c1 * c1x + c2 * c2x;
      y[i] = c0 * c0y + c1 * c1y + c2 * c2y;
      z[i] = c0 * c0z + c1 * c1z + c2 * c2z;
    }
    return;
  }
#pragma omp simd
  for (int i = 0; i < kLanes; ++i) {
    const int q = 9 * triangle_or_zero(prim[i]);
    const float c1 = b1[i], c2 = b2[i], c0 = 1.f - c1 - c2;
    x[i] = c0 * corner[q] + c1 * corner[q + 3] + c2 * corner[q + 6];
    y[i] = c0 * corner[q + 1] + c1 * corner[q + 4] + c2 * corner[q + 7];
    z[i] = c0 * corner[q + 2] + c1 * corner[q + 5] + c2 * corner[q + 8];
  }
}

// A block's geometry: the point, the unit normal on the side seen, and V.
struct PhongLanes {
  alignas(64) float px[kLanes], py[kLanes], pz[kLanes];
  alignas(64) float nx[kLanes], ny[kLanes], nz[kLanes];
  alignas(64) float vx[kLanes], vy[kLanes], vz[kLanes];
  alignas(64) std::uint32_t prim[kLanes];  // kMiss for a miss and for lanes past the end
};

// Gather: samples [first, first + kLanes) of the tile. The point is the hit's depth along the
// sample's ray (exact where the barycentric blend of the corners would round three times); the
// normal is interpolated from the triangle's corner normals. A miss gets a harmless point and
// normal, and is not shown.
void gather_phong(const PreparedScene& ps, const RayGrid& grid, const TileHits& hits,
                  std::size_t first, const BlockRays& R, PhongLanes& L) {
  const float* sign = ps.cache.face_sign.data();
  // Lanes past n are misses (shade_samples pads the last block).
  const int* prim = reinterpret_cast<const int*>(hits.prim + first);
  const float* depth = hits.depth + first;
  interpolate_corners(&ps.cache.corner_normal[0].x, prim, hits.b1 + first, hits.b2 + first, L.nx, L.ny,
                      L.nz);
  int cancelled = 0;
#pragma omp simd reduction(| : cancelled)
  for (int i = 0; i < kLanes; ++i) {
    const int p = prim[i];  // kMiss is −1 as an int
    const bool hit = p != -1;
    const int q = triangle_or_zero(p);
    const float t = hit ? depth[i] : 1.f;
    const float px = t * (grid.forward.x + grid.right.x * R.u[i] + grid.up.x * R.v[i]);
    const float py = t * (grid.forward.y + grid.right.y * R.u[i] + grid.up.y * R.v[i]);
    const float pz = t * (grid.forward.z + grid.right.z * R.u[i] + grid.up.z * R.v[i]);
    float nx = L.nx[i], ny = L.ny[i], nz = L.nz[i];
    // Normalise (seen from behind: −N); V = −P/|P|.
    const float side = sign[q];
    const float len = std::sqrt(nx * nx + ny * ny + nz * nz);
    const bool ok = len > kMinInterpolatedNormal;
    cancelled |= int(hit & !ok);
    const float k = side / (ok ? len : 1.f);
    nx *= k, ny *= k, nz *= k;
    const float d = std::sqrt(px * px + py * py + pz * pz);
    const float inv = -1.f / (d > 0.f ? d : 1.f);
    L.px[i] = px, L.py[i] = py, L.pz[i] = pz;
    L.nx[i] = nx, L.ny[i] = ny, L.nz[i] = nz;
    L.vx[i] = d > 0.f ? px * inv : nx;
    L.vy[i] = d > 0.f ? py * inv : ny;
    L.vz[i] = d > 0.f ? pz * inv : nz;
    L.prim[i] = std::uint32_t(p);
  }
  if (cancelled) {
    // Rare: a normal that cancelled takes its face's (and V, should the eye sit on P).
    for (int i = 0; i < kLanes; ++i) {
      const std::uint32_t p = L.prim[i];
      if (p == kMiss) continue;
      const float len2 = L.nx[i] * L.nx[i] + L.ny[i] * L.ny[i] + L.nz[i] * L.nz[i];
      if (len2 > kMinInterpolatedNormal * kMinInterpolatedNormal) continue;
      const glm::vec3 N = sign[p] * face_normal(ps, p);
      L.nx[i] = N.x, L.ny[i] = N.y, L.nz[i] = N.z;
      if (L.px[i] == 0.f && L.py[i] == 0.f && L.pz[i] == 0.f)
        L.vx[i] = N.x, L.vy[i] = N.y, L.vz[i] = N.z;
    }
  }
}


// The hit lanes' material: the one they all share (returned), or nullptr with each lane's in
// `per_lane`; `any_specular` says whether any of them has a specular term.
const Material* block_material(const PreparedScene& ps, const std::uint32_t* prim,
                               MaterialLanes& per_lane, bool& any_specular) {
  // The lanes' materials as one vector gather (a miss reads triangle 0's and is then ignored),
  // and whether the hits share one; a block on one triangle needs one load.
  const int* p = reinterpret_cast<const int*>(prim);
  const int one = block_triangle(p);
  std::uint32_t shared = one >= 0 ? ps.material_of[std::size_t(one)] : kMiss;
  bool uniform = one >= 0;
  if (!uniform) {
    alignas(64) std::uint32_t material[kLanes];
    const std::uint32_t* of = ps.material_of.data();
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) material[i] = of[triangle_or_zero(p[i])];
    std::uint32_t top = 0, differ = 0;
#pragma omp simd reduction(max : top)
    for (int i = 0; i < kLanes; ++i) top = p[i] != -1 && material[i] > top ? material[i] : top;
#pragma omp simd reduction(| : differ)
    for (int i = 0; i < kLanes; ++i) differ |= std::uint32_t((p[i] != -1) & (material[i] != top));
    uniform = !differ;
    shared = top;
  }
  if (uniform) {
    const Material& m = ps.materials[shared == kMiss ? 0 : shared];
    any_specular = has_specular(m);
    return &m;
  }
  any_specular = false;
  for (int i = 0; i < kLanes; ++i) {
    const Material& m = ps.materials[prim[i] == kMiss ? shared : ps.material_of[prim[i]]];
    per_lane.kar[i] = m.ka.x, per_lane.kag[i] = m.ka.y, per_lane.kab[i] = m.ka.z;
    per_lane.kdr[i] = m.kd.x, per_lane.kdg[i] = m.kd.y, per_lane.kdb[i] = m.kd.z;
    per_lane.ksr[i] = m.ks.x, per_lane.ksg[i] = m.ks.y, per_lane.ksb[i] = m.ks.z;
    per_lane.ns[i] = m.ns;
    any_specular = any_specular || has_specular(m);
  }
  return nullptr;
}


// The model over a block: ambient, then one light at a time in `omp simd` loops; the material a
// broadcast (`single`) or per lane. Writes the block's colours, misses the background.
// The lanes' visibility of a light that casts no shadow.
alignas(64) constexpr float kAllVisible[kLanes] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};

template <SpecularModel kSpecular>
void phong_model(const PreparedScene& ps, const PhongLanes& L, const Material* single,
                 const MaterialLanes& per_lane, bool any_specular, const TileHits& hits,
                 std::size_t first, std::size_t n, TileColours& out) {
  const Lighting& lighting = ps.lighting;
  alignas(64) float r[kLanes], g[kLanes], b[kLanes];
  const auto run = [&](auto material) {
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) {
      const auto m = material(i);
      r[i] = m.kar * lighting.ambient.x, g[i] = m.kag * lighting.ambient.y,
      b[i] = m.kab * lighting.ambient.z;
    }
    for (const Light& light : lighting.lights) {
      const float* __restrict visible =
          light.shadows && hits.shadow ? hits.visibility(light.shadow_index) + first : kAllVisible;
      const auto add = [&](auto directional, auto with_specular) {
        const Light l = light;  // a local copy: its loads cannot alias the lanes' stores
#pragma omp simd
        for (int i = 0; i < kLanes; ++i) {
          const auto m = material(i);
          const LaneSurface at{L.px[i], L.py[i], L.pz[i], L.nx[i], L.ny[i],
                               L.nz[i], L.vx[i], L.vy[i], L.vz[i]};
          add_light<decltype(directional)::value, kSpecular, decltype(with_specular)::value>(
              l, at, {m.kdr, m.kdg, m.kdb, m.ksr, m.ksg, m.ksb, m.ns}, visible[i],
              {r[i], g[i], b[i]});
        }
      };
      for_light_kind(light.directional, any_specular, add);
    }
  };
  struct Lane {
    float kar, kag, kab, kdr, kdg, kdb, ksr, ksg, ksb, ns;
  };
  if (single) {
    // Scalars, captured by value: each lane's "load" is a broadcast the compiler hoists.
    const Material& m = *single;
    const float kar = m.ka.x, kag = m.ka.y, kab = m.ka.z, kdr = m.kd.x, kdg = m.kd.y,
                kdb = m.kd.z, ksr = m.ks.x, ksg = m.ks.y, ksb = m.ks.z, ns = m.ns;
    run([=](int) { return Lane{kar, kag, kab, kdr, kdg, kdb, ksr, ksg, ksb, ns}; });
  } else {
    const MaterialLanes& M = per_lane;
    run([&](int i) {
      return Lane{M.kar[i], M.kag[i], M.kab[i], M.kdr[i], M.kdg[i],
                  M.kdb[i], M.ksr[i], M.ksg[i], M.ksb[i], M.ns[i]};
    });
  }
  const int lanes = int(std::min<std::size_t>(kLanes, n - first));
  const glm::vec3 bg = ps.background;
#pragma omp simd
  for (int i = 0; i < lanes; ++i) {
    const bool hit = L.prim[i] != kMiss;
    out.r[first + i] = hit ? r[i] : bg.x;
    out.g[first + i] = hit ? g[i] : bg.y;
    out.b[first + i] = hit ? b[i] : bg.z;
  }
}

// Phong over one block whose rays are known: gather, material, model.
template <SpecularModel kSpecular>
void shade_phong_block(const PreparedScene& ps, const RayGrid& grid, const TileHits& hits,
                       std::size_t first, std::size_t n, const BlockRays& rays,
                       TileColours& out) {
  PhongLanes lanes;
  MaterialLanes per_lane;
  gather_phong(ps, grid, hits, first, rays, lanes);
  bool any_specular = false;
  const Material* single = block_material(ps, lanes.prim, per_lane, any_specular);
  single = texture_materials(ps, hits, first, single, per_lane);
  phong_model<kSpecular>(ps, lanes, single, per_lane, any_specular, hits, first, n, out);
}

// Phong: the model at every sample, kLanes at a time.
template <SpecularModel kSpecular>
void shade_phong(const PreparedScene& ps, const Tile& tile, const TileHits& hits,
                 TileColours& out) {
  const std::size_t n = tile.pixels() * std::size_t(ps.spp);
  const RayGrid grid(ps.camera);
  BlockRays rays;
  for_each_hit_block(ps, hits, n, out, [&](std::size_t first) {
    block_rays(grid, tile, ps.spp, first, rays);
    shade_phong_block<kSpecular>(ps, grid, hits, first, n, rays, out);
  });
}

// Flat reads every lane's triangle unconditionally (a miss reads triangle 0) and then puts the
// background in, so that the loads are plain gathers (as interpolate_corners does).
__attribute__((noinline)) void flat_block(const float* __restrict c, const int* __restrict prim, glm::vec3 bg,
                float* __restrict r, float* __restrict g, float* __restrict b) {
  if (const int one = block_triangle(prim); one >= 0) {
    const float cr = c[3 * one], cg = c[3 * one + 1], cb = c[3 * one + 2];
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) {
      const bool hit = prim[i] != -1;
      r[i] = hit ? cr : bg.x;
      g[i] = hit ? cg : bg.y;
      b[i] = hit ? cb : bg.z;
    }
    return;
  }
#pragma omp simd
  for (int i = 0; i < kLanes; ++i) {
    const int p = prim[i];
    const int q = 3 * triangle_or_zero(p);
    const float cr = c[q], cg = c[q + 1], cb = c[q + 2];
    r[i] = p != -1 ? cr : bg.x;
    g[i] = p != -1 ? cg : bg.y;
    b[i] = p != -1 ? cb : bg.z;
  }
}

// Flat and Gouraud with shadowing lights: each one's term (per face, or blended from the
// corners) scaled by the lanes' visibility of it, added to the block's colours (r, g, b: the
// ambient and the lights that cast none; a miss keeps its background).
void add_shadowed_lights(const PreparedScene& ps, const TileHits& hits, std::size_t first,
                         bool per_corner, float* r, float* g, float* b) {
  const int* prim = reinterpret_cast<const int*>(hits.prim + first);
  alignas(64) float lr[kLanes], lg[kLanes], lb[kLanes];
  for (std::size_t l = 0; l < ps.cache.shadow_colour.size(); ++l) {
    const float* c = &ps.cache.shadow_colour[l][0].x;
    if (per_corner)
      interpolate_corners(c, prim, hits.b1 + first, hits.b2 + first, lr, lg, lb);
    else
      flat_block(c, prim, glm::vec3(0.f), lr, lg, lb);
    const float* visible = hits.visibility(int(l)) + first;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) {
      // Chosen, not scaled by 0: a miss lane's term is whatever its barycentrics gave.
      const bool hit = prim[i] != -1;
      r[i] += hit ? visible[i] * lr[i] : 0.f;
      g[i] += hit ? visible[i] * lg[i] : 0.f;
      b[i] += hit ? visible[i] * lb[i] : 0.f;
    }
  }
}

void shade_flat(const PreparedScene& ps, const TileHits& hits, std::size_t n,
                TileColours& out) {
  const float* c = &ps.cache.face_colour[0].x;
  for_each_hit_block(ps, hits, n, out, [&](std::size_t first) {
    flat_block(c, reinterpret_cast<const int*>(hits.prim + first), ps.background, out.r + first,
               out.g + first, out.b + first);
    if (hits.shadow)
      add_shadowed_lights(ps, hits, first, false, out.r + first, out.g + first, out.b + first);
    texture_colours(ps, hits, first, false, out.r + first, out.g + first, out.b + first);
  });
}

void shade_gouraud(const PreparedScene& ps, const TileHits& hits, std::size_t n,
                   TileColours& out) {
  const float* c = &ps.cache.corner_colour[0].x;  // 9 floats a triangle
  const glm::vec3 bg = ps.background;
  for_each_hit_block(ps, hits, n, out, [&](std::size_t first) {
    const std::uint32_t* prim = hits.prim + first;
    float *r = out.r + first, *g = out.g + first, *b = out.b + first;
    interpolate_corners(c, reinterpret_cast<const int*>(prim), hits.b1 + first, hits.b2 + first,
                        r, g, b);
#pragma omp simd
    for (int i = 0; i < kLanes; ++i)
      if (prim[i] == kMiss) r[i] = bg.x, g[i] = bg.y, b[i] = bg.z;
    if (hits.shadow) add_shadowed_lights(ps, hits, first, true, r, g, b);
    texture_colours(ps, hits, first, true, r, g, b);
  });
}

// Surface hits (the reference core): the model at each exact point and normal.
void shade_surfaces(const PreparedScene& ps, const TileHits& hits, std::size_t n,
                    TileColours& out) {
  for (std::size_t i = 0; i < n; ++i) {
    float visible[kMaxShadowLights];
    if (hits.shadow)
      for (int l = 0; l < ps.lighting.shadow_lights; ++l) visible[l] = hits.visibility(l)[i];
    const glm::vec3 c = hits.prim[i] == kMiss
                            ? ps.background
                            : illuminate(ps.materials[hits.material[i]], ps.lighting,
                                         hits.point[i], hits.normal[i], hits.shadow ? visible : nullptr);
    out.r[i] = c.x, out.g[i] = c.y, out.b[i] = c.z;
  }
}

}  // namespace

namespace detail {

void block_rays(const RayGrid& grid, const Tile& tile, int spp, std::size_t first, BlockRays& R) {
  const int k = samples_per_side(spp), tw = tile.width(), plane = int(tile.pixels());
  const float inv_plane = 1.f / float(plane), inv_tw = 1.f / float(tw), inv_k = 1.f / float(k);
  const float x0 = float(tile.x0), y0 = float(tile.y0);
#pragma omp simd
  for (int i = 0; i < kLanes; ++i) {
    const int index = int(first) + i;
    const int s = int((float(index) + 0.5f) * inv_plane), p = index - s * plane;
    const int row = int((float(p) + 0.5f) * inv_tw), col = p - row * tw;
    const int sj = int((float(s) + 0.5f) * inv_k), si = s - sj * k;
    // As the ray-cast core places sample (si, sj) of pixel (x0 + col, y0 + row).
    R.u[i] = grid.u(x0 + float(col) + (float(si) + 0.5f) * inv_k);
    R.v[i] = grid.v(y0 + float(row) + (float(sj) + 0.5f) * inv_k);
  }
}

}  // namespace detail

glm::vec3 illuminate(const Material& m, const Lighting& lighting, const glm::vec3& P,
                     const glm::vec3& N, const float* visible) {
  return lighting.specular == SpecularModel::Phong
             ? illuminate_with<SpecularModel::Phong>(m, lighting, P, N, visible)
             : illuminate_with<SpecularModel::Blinn>(m, lighting, P, N, visible);
}

glm::vec3 face_normal(const PreparedScene& ps, std::uint32_t prim) {
  const glm::uvec3 t = ps.triangles[prim];
  const glm::dvec3 a(ps.positions[t.x]), b(ps.positions[t.y]), c(ps.positions[t.z]);
  return glm::vec3(glm::normalize(glm::cross(b - a, c - a)));
}

void shade_samples(const PreparedScene& ps, const Tile& tile, const TileHits& hits,
                   TileColours& out) {
  const std::size_t n = tile.pixels() * std::size_t(ps.spp);
  if (n == 0) return;
  // The arrays have room for whole blocks (hits.h); the lanes past n are made misses.
  for (std::size_t i = n; i < round_up_to_lanes(n); ++i) hits.prim[i] = kMiss;
  if (hits.point) return shade_surfaces(ps, hits, n, out);
  if (ps.triangles.empty()) {  // nothing to hit: every sample is a miss
    for (std::size_t i = 0; i < n; ++i)
      out.r[i] = ps.background.x, out.g[i] = ps.background.y, out.b[i] = ps.background.z;
    return;
  }
  switch (ps.mode) {
    case ShadingMode::Flat:
      return shade_flat(ps, hits, n, out);
    case ShadingMode::Gouraud:
      return shade_gouraud(ps, hits, n, out);
    case ShadingMode::Phong:
      return ps.lighting.specular == SpecularModel::Phong
                 ? shade_phong<SpecularModel::Phong>(ps, tile, hits, out)
                 : shade_phong<SpecularModel::Blinn>(ps, tile, hits, out);
  }
}

glm::vec3 shade_hit(const PreparedScene& ps, const Hit& hit, glm::vec2 image_point) {
  alignas(64) std::uint32_t prim[kLanes];
  alignas(64) float b1[kLanes], b2[kLanes], depth[kLanes], r[kLanes], g[kLanes], b[kLanes];
  for (int i = 0; i < kLanes; ++i) prim[i] = kMiss, b1[i] = b2[i] = depth[i] = 0.f;
  TileHits hits{prim, b1, b2, depth};
  hits.set(0, hit);
  TileColours out{r, g, b};
  if (ps.mode == ShadingMode::Phong && !ps.triangles.empty()) {
    const RayGrid grid(ps.camera);
    BlockRays rays;
    for (int i = 0; i < kLanes; ++i) rays.u[i] = grid.u(image_point.x), rays.v[i] = grid.v(image_point.y);
    if (ps.lighting.specular == SpecularModel::Phong)
      shade_phong_block<SpecularModel::Phong>(ps, grid, hits, 0, 1, rays, out);
    else
      shade_phong_block<SpecularModel::Blinn>(ps, grid, hits, 0, 1, rays, out);
  } else if (ps.mode == ShadingMode::Flat && !ps.triangles.empty()) {
    shade_flat(ps, hits, 1, out);  // flat and Gouraud look only at the hit
  } else if (ps.mode == ShadingMode::Gouraud && !ps.triangles.empty()) {
    shade_gouraud(ps, hits, 1, out);
  } else {
    return ps.background;
  }
  return {r[0], g[0], b[0]};
}

}  // namespace shadelab
