#include "cores/shadow_maps.h"

#include "cores/registry.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <fmt/format.h>

#include "base/memory.h"
#include "cores/shadow_casters.h"
#include "cores/shadow_windows.h"
#include "shadelab/error.h"
#include "shading/shading.h"

namespace shadelab {

// A vertex in a face's frame: texel coordinates (u from the left, v from the top; texel centres
// at half-integers) and view depth along the face's forward.
struct MapVertex {
  double u, v, z;
};

// A triangle (or a piece of one clipped at the near plane) ready to scan: its texel vertices.
struct MapTriangle {
  MapVertex v[3];
};

namespace {


// The six faces round a point light at `origin`: +x −x +y −y +z −z, each 90° wide.
std::vector<ShadowMaps::Face> cube_faces(const glm::vec3& origin, float near) {
  const glm::vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<ShadowMaps::Face> faces(6);
  for (int f = 0; f < 6; ++f) {
    ShadowMaps::Face& face = faces[std::size_t(f)];
    face.origin = origin;
    face.forward = axes[f];
    face.up = f == 2 ? glm::vec3(0, 0, -1) : f == 3 ? glm::vec3(0, 0, 1) : glm::vec3(0, 1, 0);
    face.right = glm::cross(face.forward, face.up);
    face.near = near;
  }
  return faces;
}

// The face at the side of the cube that `rel` (from the light) points through.
int cube_face(const glm::vec3& rel) {
  const glm::vec3 a = glm::abs(rel);
  if (a.x >= a.y && a.x >= a.z) return rel.x >= 0 ? 0 : 1;
  if (a.y >= a.z) return rel.y >= 0 ? 2 : 3;
  return rel.z >= 0 ? 4 : 5;
}

// A directional light's one face: orthographic along the light, the square round the scene's
// box as the light sees it.
ShadowMaps::Face orthographic_face(const std::vector<glm::vec3>& positions, const glm::vec3& to_light) {
  ShadowMaps::Face face;
  face.orthographic = true;
  face.forward = -glm::normalize(to_light);
  const glm::vec3 helper = std::abs(face.forward.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
  face.right = glm::normalize(glm::cross(face.forward, helper));
  face.up = glm::cross(face.right, face.forward);
  glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (const glm::vec3& p : positions) {
    const glm::dvec3 q(glm::dot(p, face.right), glm::dot(p, face.up), glm::dot(p, face.forward));
    lo = glm::min(lo, q), hi = glm::max(hi, q);
  }
  if (!(lo.x <= hi.x)) lo = hi = glm::dvec3(0.0);
  const glm::dvec3 c = 0.5 * (lo + hi);
  face.origin = glm::vec3(c.x * glm::dvec3(face.right) + c.y * glm::dvec3(face.up) +
                          c.z * glm::dvec3(face.forward));
  // A little wider than the box, so that its edges fall inside texels, not on the border.
  face.half_extent = float(std::max({0.5 * (hi.x - lo.x), 0.5 * (hi.y - lo.y), 1e-30}) * 1.01);
  return face;
}

// Point p in the face's frame: x along right, y along up, z (its depth) along forward.
glm::dvec3 face_coordinates(const ShadowMaps::Face& f, const glm::dvec3& p) {
  const glm::dvec3 rel = p - glm::dvec3(f.origin);
  return {glm::dot(rel, glm::dvec3(f.right)), glm::dot(rel, glm::dvec3(f.up)),
          glm::dot(rel, glm::dvec3(f.forward))};
}

// A point at face coordinates q on the face's size² texel grid.
MapVertex map_vertex(const ShadowMaps::Face& f, const glm::dvec3& q, int size) {
  const double sx = f.orthographic ? q.x / f.half_extent : q.x / q.z;
  const double sy = f.orthographic ? q.y / f.half_extent : q.y / q.z;
  return {0.5 * (sx + 1.0) * size, 0.5 * (1.0 - sy) * size, q.z};
}

MapVertex project(const ShadowMaps::Face& f, const glm::dvec3& p, int size) {
  return map_vertex(f, face_coordinates(f, p), size);
}

// The triangle (a, b, c) seen by the face: 0, 1 or 2 pieces in front of its near plane, in
// out[0], out[1]; how many.
int clip_and_project(const ShadowMaps::Face& f, const glm::dvec3& a, const glm::dvec3& b,
                     const glm::dvec3& c, int size, MapTriangle out[2]) {
  const glm::dvec3 corners[3] = {a, b, c};
  const glm::dvec3 q[3] = {face_coordinates(f, a), face_coordinates(f, b), face_coordinates(f, c)};
  const auto whole = [&] {
    for (int i = 0; i < 3; ++i) out[0].v[i] = map_vertex(f, q[i], size);
    return 1;
  };
  if (f.orthographic) return whole();
  // A triangle wholly beyond one side of the face's frustum (each side a half-space, which holds
  // the triangle's clipped piece too) projects off the face: nothing to clip or project.
  const auto beyond = [&](double sx, double sy) {  // all three past the side sx·x + sy·y = z
    for (const glm::dvec3& p : q)
      if (!(sx * p.x + sy * p.y > p.z)) return false;
    return true;
  };
  if (beyond(1, 0) || beyond(-1, 0) || beyond(0, 1) || beyond(0, -1)) return 0;
  // Each corner's depth beyond the near plane.
  const double d[3] = {q[0].z - f.near, q[1].z - f.near, q[2].z - f.near};
  if (d[0] >= 0 && d[1] >= 0 && d[2] >= 0) return whole();
  glm::dvec3 poly[4];
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (d[i] >= 0) poly[n++] = corners[i];
    if ((d[i] >= 0) != (d[j] >= 0))
      poly[n++] = corners[i] + (d[i] / (d[i] - d[j])) * (corners[j] - corners[i]);
  }
  for (int i = 1; i + 1 < n; ++i)
    out[i - 1] = {{project(f, poly[0], size), project(f, poly[i], size), project(f, poly[i + 1], size)}};
  return std::max(0, n - 2);
}

// Scan-converts one triangle into the tile [x0, x1) × [y0, y1) of a face's keys: every texel
// centre inside it or on an edge (inclusive, so that neighbours leave no crack for light to leak
// through) keeps the nearest surface's key, the larger — 1/z for a perspective face (linear
// across the map: no division a texel), −z for an orthographic one (Face::depth).
// `depth` holds the face's window (Face::x0, y0: `origin`), `stride` texels a row.
void scan(const MapTriangle& t, bool perspective, int x0, int y0, int x1, int y1,
          const glm::ivec2& origin, int stride, float* depth) {
  const MapVertex &a = t.v[0], &b = t.v[1], &c = t.v[2];
  const double area = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
  if (area == 0) return;
  // The box, clamped to the tile in double (a vertex near the near plane lands far off the map).
  const auto lo = [](double t, int at) { return int(std::max(double(at), std::floor(t - 0.5))); };
  const auto hi = [](double t, int at) { return int(std::min(double(at), std::ceil(t + 0.5))); };
  const int bx0 = lo(std::min({a.u, b.u, c.u}), x0), bx1 = hi(std::max({a.u, b.u, c.u}), x1);
  // The rows: those whose texel centres (y + ½) lie in the triangle's span of v, and 10⁻⁶ texel
  // either side of it. A centre beyond that is outside the triangle by far more than its
  // barycentrics' rounding, and each row's are evaluated afresh from its own centre: the rows
  // kept get the same values, the rows left out held no texel the triangle covers. (The columns
  // start where they did: a row's barycentrics step from its first column.)
  const double v_lo = std::min({a.v, b.v, c.v}), v_hi = std::max({a.v, b.v, c.v});
  const int by0 = int(std::min(double(y1), std::max(double(y0), std::ceil(v_lo - 0.5 - 1e-6))));
  const int by1 =
      int(std::max(double(y0), std::min(double(y1), std::floor(v_hi - 0.5 + 1e-6) + 1.0)));
  const double inv = 1.0 / area;
  const double qa = perspective ? 1.0 / a.z : -a.z, qb = perspective ? 1.0 / b.z : -b.z,
               qc = perspective ? 1.0 / c.z : -c.z;
  // Barycentrics by the edge functions, signed by the triangle's winding: each is affine in the
  // texel's centre, so it steps by a constant along a row (evaluated afresh at each row's start).
  const double w1_x = (c.v - a.v) * inv, w1_y = -(c.u - a.u) * inv;
  const double w2_x = -(b.v - a.v) * inv, w2_y = (b.u - a.u) * inv;
  const double dqb = qb - qa, dqc = qc - qa;
  for (int y = by0; y < by1; ++y) {
    const double dy = y + 0.5 - a.v, dx = bx0 + 0.5 - a.u;
    const double w1_row = w1_x * dx + w1_y * dy, w2_row = w2_x * dx + w2_y * dy;
    float* __restrict row = depth + std::size_t(y - origin.y) * std::size_t(stride) +
                            std::size_t(bx0 - origin.x);
    // Branch-free, each texel's barycentrics from the row's start (nothing accumulates): it
    // vectorises. The run is padded to whole vectors of 8 texels (short rows would otherwise
    // take the scalar remainder), within the tile (whose texels are this thread's alone); the
    // padding's texels are left as they are.
    const int cols = bx1 - bx0, run = std::min((cols + 7) & ~7, x1 - bx0);
#pragma omp simd
    for (int i = 0; i < run; ++i) {
      const double w1 = w1_row + i * w1_x, w2 = w2_row + i * w2_x, w0 = 1.0 - w1 - w2;
      const bool inside = (i < cols) & (w0 >= 0) & (w1 >= 0) & (w2 >= 0);
      const float q = float(qa + w1 * dqb + w2 * dqc);
      row[i] = (inside & (q > row[i])) ? q : row[i];
    }
  }
}

}  // namespace

std::size_t shadow_map_bytes(const Lighting& lighting, int size) {
  std::uint64_t faces = 0;
  for (const Light& l : lighting.lights)
    if (l.shadows) faces += std::uint64_t(shadow_map_faces(l.directional));
  return std::size_t(shadow_map_bytes(faces, size));
}

ShadowMaps::ShadowMaps(const PreparedScene& ps, ShadowMapSettings settings)
    : ps_(ps), settings_(settings) {}
ShadowMaps::~ShadowMaps() = default;

void ShadowMaps::render(int threads) {
  if (rendered_) return;
  const std::size_t bytes = shadow_map_bytes(ps_.lighting, settings_.size);
  if (bytes > available_memory())
    throw RunError(fmt::format("the shadow maps need {} ({}² texels a face); {} of memory is "
                               "available: give --shadow-map a smaller size",
                               human_bytes(double(bytes)), settings_.size,
                               human_bytes(double(available_memory()))));
  // The near plane of a point light's faces: as the camera's, a fraction of the scene's size.
  const float near = float(near_distance(CameraDesc{}, bounds_of(ps_.positions)));
  faces_.clear();
  faces_.resize(std::size_t(ps_.lighting.shadow_lights));
  for (const Light& l : ps_.lighting.lights)
    if (l.shadows) {
      std::vector<Face>& faces = faces_[std::size_t(l.shadow_index)];
      if (l.directional)
        faces.push_back(orthographic_face(ps_.positions, l.to_light));
      else
        faces = cube_faces(l.position, near);
    }
  const std::vector<std::vector<char>> casts = triangle_casters();
  std::vector<std::vector<std::uint8_t>> reaches;
  find_windows(ps_, settings_, casts, faces_, threads, reaches);
  shadowed_ = shadowed_triangles(ps_, settings_, casts, faces_, threads);
  keys_.clear();
  cubes_.assign(faces_.size(), CubeWindows{});
  for (std::size_t l = 0; l < faces_.size(); ++l) render_faces(l, casts[l], reaches[l], threads);
  rendered_ = true;
}

std::vector<std::vector<char>> ShadowMaps::triangle_casters() const {
  // Per shadowing light, per triangle, whether its object casts (shadow_casters; with whole
  // faces, the baseline, every object casts). Empty where every one does.
  std::vector<std::vector<char>> out(faces_.size());
  if (!settings_.windows || !settings_.leave_out_planes) return out;
  const std::vector<std::vector<char>> objects = shadow_casters(ps_);
  for (std::size_t l = 0; l < out.size(); ++l) {
    if (std::all_of(objects[l].begin(), objects[l].end(), [](char c) { return c != 0; })) continue;
    out[l].resize(ps_.triangles.size());
    for (std::size_t o = 0; o < ps_.objects; ++o)
      std::fill(out[l].begin() + ps_.object_first[o], out[l].begin() + ps_.object_first[o + 1],
                objects[l][o]);
  }
  return out;
}

void ShadowMaps::render_faces(std::size_t l, const std::vector<char>& casts,
                              const std::vector<std::uint8_t>& reaches, int threads) {
  std::vector<Face>& faces = faces_[l];
  std::size_t texels = 0;
  for (const Face& f : faces) texels += std::size_t(f.w) * std::size_t(f.h);
  // Not initialised here: each tile clears its own texels (render_face), in parallel. At least
  // one key, −∞, for the lookups that read one where there is none (test_cube).
  keys_.emplace_back(new float[std::max<std::size_t>(texels, 1)]);
  if (texels == 0) keys_.back()[0] = -std::numeric_limits<float>::infinity();
  std::size_t offset = 0;  // face i's keys from here (below 2³¹: 6 faces of at most 16384²)
  for (std::size_t i = 0; i < faces.size(); ++i) {
    Face& f = faces[i];
    f.depth = keys_.back().get() + offset;
    render_face(f, casts, reaches, int(i), threads);
    if (faces.size() == 6) {
      CubeWindows& w = cubes_[l];
      w.x0[i] = f.x0, w.y0[i] = f.y0, w.x1[i] = f.x0 + f.w - 1, w.y1[i] = f.y0 + f.h - 1;
      w.w[i] = f.w, w.offset[i] = int(offset);
    }
    offset += std::size_t(f.w) * std::size_t(f.h);
  }
}

std::size_t ShadowMaps::texels() const {
  std::size_t n = 0;
  for (const auto& faces : faces_)
    for (const Face& f : faces) n += std::size_t(f.w) * std::size_t(f.h);
  return n;
}

// A thread's share of a face's triangles: per tile of the face's window, the triangles whose
// pieces' box may cover a texel of it, in triangle order.
struct MapBins {
  std::vector<std::vector<std::uint32_t>> tiles;
  // Bins triangle t to the tiles of f's window whose texels its n pieces' box may cover.
  void add(std::uint32_t t, const MapTriangle* pieces, int n, const ShadowMaps::Face& f,
           int tiles_x, int tiles_y) {
    double lo_u = HUGE_VAL, hi_u = -HUGE_VAL, lo_v = HUGE_VAL, hi_v = -HUGE_VAL;
    for (int k = 0; k < n; ++k)
      for (const MapVertex& v : pieces[k].v)
        lo_u = std::min(lo_u, v.u), hi_u = std::max(hi_u, v.u), lo_v = std::min(lo_v, v.v),
        hi_v = std::max(hi_v, v.v);
    // The box in the window's texels.
    lo_u -= f.x0, hi_u -= f.x0, lo_v -= f.y0, hi_v -= f.y0;
    if (hi_u < 0 || hi_v < 0 || lo_u > f.w || lo_v > f.h) return;
    const auto tile_of = [&](double t, int extent, int tiles) {  // clamped in double: no overflow
      return std::clamp(int(std::clamp(t, 0.0, double(extent - 1))) / kMapTile, 0, tiles - 1);
    };
    // The tiles that hold a texel centre (x + ½) within the box and 10⁻⁶ texel round it (scan's
    // rows: a centre further out is not covered).
    const int tx0 = tile_of(lo_u - 0.5 - 1e-6, f.w, tiles_x),
              tx1 = tile_of(hi_u - 0.5 + 1e-6, f.w, tiles_x);
    const int ty0 = tile_of(lo_v - 0.5 - 1e-6, f.h, tiles_y),
              ty1 = tile_of(hi_v - 0.5 + 1e-6, f.h, tiles_y);
    for (int ty = ty0; ty <= ty1; ++ty)
      for (int tx = tx0; tx <= tx1; ++tx)
        tiles[std::size_t(ty) * std::size_t(tiles_x) + std::size_t(tx)].push_back(t);
  }
};

void ShadowMaps::render_face(Face& face, const std::vector<char>& casts,
                             const std::vector<std::uint8_t>& reaches, int number,
                             int threads) const {
  const int size = settings_.size;
  if (face.w == 0 || face.h == 0) return;
  const int tiles_x = tiles_across(face.w, kMapTile), tiles_y = tiles_across(face.h, kMapTile);
  const std::size_t nt = ps_.triangles.size();
  const auto project_triangle = [&](std::size_t i, MapTriangle pieces[2]) {
    const glm::uvec3 t = ps_.triangles[i];
    return clip_and_project(face, glm::dvec3(ps_.positions[t.x]), glm::dvec3(ps_.positions[t.y]),
                            glm::dvec3(ps_.positions[t.z]), size, pieces);
  };
  bins_.resize(std::size_t(team_size(threads)));
  for (MapBins& b : bins_) {
    b.tiles.resize(std::size_t(tiles_x) * std::size_t(tiles_y));
    for (std::vector<std::uint32_t>& t : b.tiles) t.clear();
  }
  // Each thread bins a run of the triangles that cast to the tiles their pieces touch, in
  // order: a tile's triangles, thread after thread, are in triangle order. The pieces are not
  // kept: each tile projects its triangles again (a few dozen operations a triangle, where
  // keeping them would be an array of 72 bytes a triangle for the first frame to fault in).
  parallel_team(threads, [&](int me, int team) {
    MapBins& mine = bins_[std::size_t(me)];
    const std::size_t first = nt * std::size_t(me) / std::size_t(team),
                      last = nt * std::size_t(me + 1) / std::size_t(team);
    for (std::size_t i = first; i < last; ++i) {
      if (!casts.empty() && !casts[i]) continue;
      if (!reaches.empty() && !(reaches[i] >> number & 1)) continue;  // its ball misses the face
      MapTriangle pieces[2];
      if (const int n = project_triangle(i, pieces))
        mine.add(std::uint32_t(i), pieces, n, face, tiles_x, tiles_y);
    }
  });
  float* depth = face.depth;
  const glm::ivec2 origin(face.x0, face.y0);
  for_each_tile(face.w, face.h, kMapTile, threads, [&](const Tile& tile, int) {
    for (int y = tile.y0; y < tile.y1; ++y)
      std::fill(depth + std::size_t(y) * std::size_t(face.w) + std::size_t(tile.x0),
                depth + std::size_t(y) * std::size_t(face.w) + std::size_t(tile.x1),
                -std::numeric_limits<float>::infinity());
    const std::size_t bin = std::size_t(tile.y0 / kMapTile) * std::size_t(tiles_x) +
                            std::size_t(tile.x0 / kMapTile);
    for (const MapBins& b : bins_)
      for (const std::uint32_t i : b.tiles[bin]) {
        MapTriangle pieces[2];
        const int n = project_triangle(i, pieces);
        for (int k = 0; k < n; ++k)
          scan(pieces[k], !face.orthographic, tile.x0 + face.x0, tile.y0 + face.y0,
               tile.x1 + face.x0, tile.y1 + face.y0, origin, face.w, depth);
      }
  });
}

namespace {

// A receiver at (x, y, z) in a face's frame (scale: 1/z, or 1 / the half extent of an
// orthographic face), its surface at cosine c (at least 10⁻³) to the light: the texel it falls
// in and its depth moved towards the light by the bias, `r` the filter's reach.
struct Placed {
  int cx, cy;
  float moved;
};
inline Placed place(float x, float y, float z, float scale, float c, const ShadowMapSettings& s,
                    int r) {
  const int size = s.size;
  const float u = 0.5f * (x * scale + 1.f) * float(size), v = 0.5f * (1.f - y * scale) * float(size);
  // The bias: the texel's width where the receiver is, times the constant plus the slope
  // (tan θ between the surface's normal and the light, at most 10). A filter's tests reach r
  // texels from the receiver's, where a slope's depth has moved r texels' worth: the slope bias
  // grows with them.
  const float texel = 2.f / (scale * float(size));
  const float tan_theta = std::min(10.f, std::sqrt(std::max(0.f, 1.f - c * c)) / c);
  const float bias = texel * float(s.bias + s.slope_bias * tan_theta * (1 + r));
  return {int(std::clamp(std::floor(u), 0.f, float(size - 1))),
          int(std::clamp(std::floor(v), 0.f, float(size - 1))), z - bias};
}

}  // namespace

ShadowMaps::Probe ShadowMaps::locate(const Face* faces, const glm::vec3& O, const glm::vec3& g,
                                     const glm::vec3& to_light, bool directional) const {
  const Face& f = directional ? faces[0] : faces[cube_face(O - faces[0].origin)];
  // The receiver in the face's frame, in float (a texel is 2⁻¹¹ of the face at 2048²: float's
  // 2⁻²⁴ is far below it).
  const glm::vec3 rel = O - f.origin;
  const float x = glm::dot(rel, f.right), y = glm::dot(rel, f.up), z = glm::dot(rel, f.forward);
  if (!f.orthographic && !(z > 0.f)) return {};
  const float scale = f.orthographic ? 1.f / f.half_extent : 1.f / z;
  const float c = std::max(1e-3f, std::abs(glm::dot(g, to_light)) / glm::length(to_light));
  const Placed at = place(x, y, z, scale, c, settings_, filter_size() / 2);
  // In the map's keys: 1/z (perspective) or −z (orthographic); lit where the receiver's key,
  // moved towards the light by the bias, is at least the nearest surface's.
  const float receiver = f.orthographic ? -at.moved : at.moved > 0.f ? 1.f / at.moved : HUGE_VALF;
  if (f.w == 0) return {};  // a face that holds no caster where receivers look
  return {&f, at.cx, at.cy, receiver};
}

float ShadowMaps::visibility(const Probe& p) const {
  if (!p.face) return 1.f;
  // The face's window holds every texel that a receiver's filter reaches and a caster covers
  // (find_windows): a texel outside it holds no caster, and the test there is lit.
  const Face& f = *p.face;
  const int last = settings_.size - 1;
  const auto lit = [&](int x, int y) {  // one test at texel (x, y), clamped to the face
    x = std::clamp(x, 0, last) - f.x0, y = std::clamp(y, 0, last) - f.y0;
    if (x < 0 || y < 0 || x >= f.w || y >= f.h) return 1;  // no caster there (find_windows)
    return int(p.receiver >= f.depth[std::size_t(y) * std::size_t(f.w) + std::size_t(x)]);
  };
  const int k = filter_size(), r = k / 2;
  if (k == 1) return float(lit(p.cx, p.cy));  // without the filter's loop, which GCC vectorises
  int count = 0;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) count += lit(p.cx + dx, p.cy + dy);
  return float(count) / float(k * k);
}

void ShadowMaps::locate_cube(const Face* faces, const ShadowLanes& S, const Light& light,
                             Lanes& out) const {
  // locate() for a point light, over the block's lanes in one loop that vectorises. The cube's
  // faces are axis-aligned (cube_faces): a lane's coordinates in its face's frame are its
  // coordinates from the light, signed and permuted, exactly what locate's dot products give.
  const int r = filter_size() / 2;
  const glm::vec3 origin = faces[0].origin;
#pragma omp simd
  for (int i = 0; i < kLanes; ++i) {
    const float rx = S.ox[i] - origin.x, ry = S.oy[i] - origin.y, rz = S.oz[i] - origin.z;
    const float ax = std::abs(rx), ay = std::abs(ry), az = std::abs(rz);
    // cube_face: +x −x +y −y +z −z, and the face's (right, up, forward) coordinates.
    const bool on_x = ax >= ay && ax >= az, on_y = !on_x && ay >= az;
    const bool positive = on_x ? rx >= 0 : on_y ? ry >= 0 : rz >= 0;
    const int f = (on_x ? 0 : on_y ? 2 : 4) + (positive ? 0 : 1);
    const float x = on_x ? (positive ? rz : -rz) : on_y || positive ? -rx : rx;
    const float y = on_y ? (positive ? -rz : rz) : ry;
    const float z = positive ? (on_x ? rx : on_y ? ry : rz) : (on_x ? -rx : on_y ? -ry : -rz);
    // As in locate() (a lane with no face given finite values all the same). glm::dot and
    // glm::length written out (in their order of operations: the same floats), which GCC does
    // not vectorise in this loop.
    const float scale = z > 0.f ? 1.f / z : 0.f;
    const float lx = light.position.x - S.ox[i], ly = light.position.y - S.oy[i],
                lz = light.position.z - S.oz[i];
    const float g_dot_l = S.gx[i] * lx + S.gy[i] * ly + S.gz[i] * lz;
    const float c = std::max(1e-3f, std::abs(g_dot_l) / std::sqrt(lx * lx + ly * ly + lz * lz));
    const Placed at = place(x, y, z, scale, c, settings_, r);
    out.face[i] = z > 0.f ? f : -1;
    out.receiver[i] = at.moved > 0.f ? 1.f / at.moved : HUGE_VALF;
    out.cx[i] = at.cx, out.cy[i] = at.cy;
  }
}

void ShadowMaps::test_cube(const CubeWindows& W, const float* keys, const Lanes& lanes,
                           const int* matters, float* visible) {
  // visibility() of each lane's probe with one test, in one loop that vectorises: the lanes'
  // keys gathered from the light's one block. The same test: lit where the receiver's key is at
  // least the texel's (place() keeps the texel in its face). A lane with no face, or outside its
  // face's window (no caster there), or whose visibility cannot matter is left as it is (lit).
  // Most blocks fall on one face: its window is then read once, not gathered lane by lane.
  int lo = lanes.face[0], hi = lanes.face[0];
  for (int i = 1; i < kLanes; ++i)
    lo = std::min(lo, lanes.face[i]), hi = std::max(hi, lanes.face[i]);
  const auto test = [&](const auto& window) {
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) {
      const int f = lanes.face[i], g = f >= 0 ? f : 0;
      const CubeWindows::Of w = window(g);
      const int x = lanes.cx[i] - w.x0, y = lanes.cy[i] - w.y0;
      const bool valid = (matters[i] != 0) & (f >= 0) & (x >= 0) & (y >= 0) &
                         (lanes.cx[i] <= w.x1) & (lanes.cy[i] <= w.y1);
      const float key = keys[valid ? w.offset + y * w.w + x : 0];
      visible[i] = valid ? float(lanes.receiver[i] >= key) : visible[i];
    }
  };
  if (lo == hi && lo >= 0) {
    const CubeWindows::Of one = W.of(lo);
    test([one](int) { return one; });
  } else {
    test([&](int g) { return W.of(g); });
  }
}

void ShadowMaps::look_up(const Tile& tile, TileHits& hits) const {
  for_each_shadow_block(ps_, tile, hits, [&](const ShadowLanes& S, const Light& light,
                                             float* visible, const int* matters) {
    const Face* faces = faces_[std::size_t(light.shadow_index)].data();
    // Every lane's texel first, then the tests: the lanes' loads from the map (most of a
    // lookup's time is waiting on them) are then independent and overlap.
    Probe probes[kLanes];
    if (light.directional) {
      for (int i = 0; i < kLanes; ++i)
        if (matters[i])
          probes[i] = locate(faces, glm::vec3(S.ox[i], S.oy[i], S.oz[i]),
                             glm::vec3(S.gx[i], S.gy[i], S.gz[i]), S.towards(i, light), true);
    } else {
      Lanes lanes;
      locate_cube(faces, S, light, lanes);
      if (filter_size() == 1) {
        test_cube(cubes_[std::size_t(light.shadow_index)],
                  keys_[std::size_t(light.shadow_index)].get(), lanes, matters, visible);
        return;
      }
      for (int i = 0; i < kLanes; ++i) {
        const int f = lanes.face[i];
        if (matters[i] && f >= 0 && faces[f].w > 0)
          probes[i] = {&faces[f], lanes.cx[i], lanes.cy[i], lanes.receiver[i]};
      }
    }
    for (int i = 0; i < kLanes; ++i)
      if (matters[i]) visible[i] = visibility(probes[i]);
  }, [&](const std::uint32_t* prim) {
    // No lane on a triangle that a caster's texels may reach (shadowed_triangles).
    if (shadowed_.empty()) return false;
    for (int i = 0; i < kLanes; ++i)
      if (prim[i] != kMiss && shadowed_[prim[i]]) return false;
    return true;
  });
}

}  // namespace shadelab
