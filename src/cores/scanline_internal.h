// The scanline core's insides shared by its two files: screen-space triangles and their set-up
// (scanline.cpp scans them) and the frame's bins (scanline_bins.cpp projects, clips and bins
// the triangles into them).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "cores/scanline.h"
#include "shadelab/allocator.h"
#include "shadelab/prepare.h"

namespace shadelab::scanline_detail {

// A vertex in screen space: pixel coordinates (x right, y down), q = 1/w, and the barycentrics
// (b1, b2) of the original triangle at this point.
struct ScreenVertex {
  double x, y, q;
  double b1, b2;
};

// A piece of a triangle that crossed the near plane.
struct ClippedTriangle {
  ScreenVertex v[3];
  std::uint32_t prim;
};

// A vertex in clip space: x, y scaled so that the image spans [−w, w]; w is the view depth.
struct ClipVertex {
  double x, y, w;
  double b1, b2;
};

// Screen coordinates are clamped to this many pixels beyond the image before they are turned
// into integer rows and columns: far enough to change nothing, near enough never to overflow.
constexpr double kGuard = 1 << 20;

// The attributes interpolated over a triangle: q = 1/w and the two barycentric terms (a/w in
// the perspective-correct form, a itself in the screen-space form).
struct Attr {
  double q, a1, a2;
  Attr operator-(const Attr& o) const { return {q - o.q, a1 - o.a1, a2 - o.a2}; }
  Attr operator*(double s) const { return {q * s, a1 * s, a2 * s}; }
  Attr operator+(const Attr& o) const { return {q + o.q, a1 + o.a1, a2 + o.a2}; }
};
inline Attr attr_of(const ScreenVertex& v, bool screen_space) {
  return screen_space ? Attr{v.q, v.b1, v.b2} : Attr{v.q, v.b1 * v.q, v.b2 * v.q};
}

// An edge from p0 (the upper end, p0.y < p1.y) to p1: where it crosses row y, and the
// attributes there (the notes' I4 = ((y − y2)·I1 + (y1 − y)·I2)/(y1 − y2), as a step from p0).
// The same two endpoints always give the same intercept bits, whichever triangle asks: that is
// what makes the fill rule hold across shared edges.
struct Edge {
  double x0, y0, slope;  // x(y) = x0 + (y − y0)·slope
  Attr a0, da_dy;
  Edge() = default;
  Edge(const ScreenVertex& p0, const ScreenVertex& p1, const Attr& a_0, const Attr& a_1)
      : x0(p0.x),
        y0(p0.y),
        slope((p1.x - p0.x) / (p1.y - p0.y)),
        a0(a_0),
        da_dy((a_1 - a_0) * (1.0 / (p1.y - p0.y))) {}
  double x(double y) const { return x0 + (y - y0) * slope; }
  Attr attr(double y) const { return a0 + da_dy * (y - y0); }
};

// The first sample index at or after coordinate v (in pixels) on an axis with k samples per
// pixel: samples sit at (c + 0.5)/k. Clamped, so far-off vertices cannot overflow.
inline int first_sample_at_or_after(double v, int k) {
  return int(std::ceil(std::min(std::max(v, -kGuard), kGuard) * k - 0.5));  // vectorises
}

// A screen triangle set up for scan conversion, once a frame: its edges, sorted top to bottom,
// and the attributes' gradient across a span.
struct TriangleSetup {
  Edge long_edge, upper, lower;  // top→bottom, and the short edges top→mid, mid→bottom
  Attr d;                        // ∂(q, a1, a2)/∂x
  int r0, r1, rmid;              // sample rows [r0, r1); the lower short edge from rmid on
  std::uint32_t prim;
  bool long_edge_left;
};

// Sets up the triangle (a, b, c) at k samples per pixel side. False when it covers no sample:
// no area on screen (then no ray hits it either) or no sample row between its top and bottom.
__attribute__((always_inline)) inline bool set_up(const ScreenVertex& a, const ScreenVertex& b,
                                                  const ScreenVertex& c, std::uint32_t prim,
                                                  int k, bool screen_space, TriangleSetup& t) {
  // Sort by y, then x: the same order for every triangle sharing an edge.
  const ScreenVertex* v[3] = {&a, &b, &c};
  const auto above = [](const ScreenVertex* p, const ScreenVertex* q) {
    return p->y < q->y || (p->y == q->y && p->x < q->x);
  };
  if (above(v[1], v[0])) std::swap(v[0], v[1]);
  if (above(v[2], v[1])) std::swap(v[1], v[2]);
  if (above(v[1], v[0])) std::swap(v[0], v[1]);
  const ScreenVertex &top = *v[0], &mid = *v[1], &bot = *v[2];
  const double cross = (bot.x - top.x) * (mid.y - top.y) - (bot.y - top.y) * (mid.x - top.x);
  if (!(cross != 0.0)) return false;
  // Sample rows r with top.y ≤ (r + ½)/k < bot.y: a row through the top vertex is in, through
  // the bottom one out (the top-left rule's "top"); mid.y splits the two short edges alike.
  t.r0 = first_sample_at_or_after(top.y, k);
  t.r1 = first_sample_at_or_after(bot.y, k);
  if (t.r0 >= t.r1) return false;
  t.rmid = first_sample_at_or_after(mid.y, k);
  t.long_edge_left = cross < 0.0;
  t.prim = prim;
  const Attr at_top = attr_of(top, screen_space), at_mid = attr_of(mid, screen_space),
             at_bot = attr_of(bot, screen_space);
  t.long_edge = Edge(top, bot, at_top, at_bot);
  // A short edge with no row of its own (mid.y == top.y or bot.y) is never asked for.
  t.upper = mid.y > top.y ? Edge(top, mid, at_top, at_mid) : t.long_edge;
  t.lower = bot.y > mid.y ? Edge(mid, bot, at_mid, at_bot) : t.long_edge;
  // Across a span Ip = I4 + (x − x4)·(I5 − I4)/(x5 − x4): on a plane the last factor is the
  // same on every row, so it is computed once, from the corners.
  const double inv = -1.0 / cross;
  const Attr e1 = at_mid - at_top, e2 = at_bot - at_top;
  const double y1 = mid.y - top.y, y2 = bot.y - top.y;
  t.d = {(e1.q * y2 - e2.q * y1) * inv, (e1.a1 * y2 - e2.a1 * y1) * inv,
         (e1.a2 * y2 - e2.a2 * y1) * inv};
  return true;
}

}  // namespace shadelab::scanline_detail

namespace shadelab {

// The frame's projected vertices, clipped pieces and per-tile bins.
struct ScanlineCore::Bins {
  using ScreenVertex = scanline_detail::ScreenVertex;
  using ClippedTriangle = scanline_detail::ClippedTriangle;
  using ClipVertex = scanline_detail::ClipVertex;
  using TriangleSetup = scanline_detail::TriangleSetup;

  const PreparedScene& ps;
  int width, height, k;  // k² samples per pixel
  int tiles_x, tiles_y;
  // per vertex: x, y, q = 1/w (valid when w >= near), w; not zero-filled: project() first touches
  // it in parallel (a 4 KiB page fault costs ~8 µs on this VM: 1.7 ms for 26k vertices in one thread)
  AlignedVector<glm::dvec4> screen;
  // Per chunk of triangles (one a thread, binned in one pass), kept from frame to frame so
  // that the next frame reuses the memory: the pieces its triangles were clipped into, the
  // set-ups of its triangles that reach four or more tiles, and per tile the chunk's items in
  // ascending triangle order (a tile's bin is its items of chunk 0, then of chunk 1, …).
  // An item's top two bits say what its other 30 index: a triangle (set up by the tile that
  // scans it), a piece of the chunk (likewise), or a set-up of the chunk.
  static constexpr std::uint32_t kTriangle = 0u << 30, kPiece = 1u << 30, kSetUp = 2u << 30,
                                 kKind = 3u << 30;
  static_assert(3 * kMaxTriangles < (std::size_t(1) << 30),
                "a chunk's triangles, pieces (two a triangle at most) and set-ups fit 30 bits");
  struct Chunk {
    std::vector<ClippedTriangle> pieces;
    std::vector<TriangleSetup> setups;
    std::vector<std::vector<std::uint32_t>> bins;  // per tile
  };
  std::vector<Chunk> chunks;
  int binned_tiles = 0;  // the tile count the chunks' bins were made for

  explicit Bins(const PreparedScene& p) : ps(p) {}

  ClipVertex to_clip(const glm::vec3& p) const {
    const CameraFrame& c = ps.camera;
    const glm::dvec3 P(p);
    const double tan_y = c.tan_half_fov, tan_x = double(c.tan_half_fov) * double(c.aspect);
    return {glm::dot(P, glm::dvec3(c.right)) / tan_x, glm::dot(P, glm::dvec3(c.up)) / tan_y,
            glm::dot(P, glm::dvec3(c.forward)), 0.0, 0.0};
  }
  // The perspective divide and viewport: pixel x = (x/w + 1)·W/2, y = (1 − y/w)·H/2, exactly the
  // inverse of CameraFrame::ray_direction.
  ScreenVertex to_screen(const ClipVertex& c) const {
    const double q = 1.0 / c.w;
    return {(c.x * q + 1.0) * 0.5 * width, (1.0 - c.y * q) * 0.5 * height, q, c.b1, c.b2};
  }

  // An unclipped triangle's corners, with the barycentrics of corners 1 and 2.
  void corners(std::uint32_t t, ScreenVertex v[3]) const {
    for (int j = 0; j < 3; ++j) {
      const glm::dvec4& s = screen[ps.triangles[t][j]];
      v[j] = {s.x, s.y, s.z, double(j == 1), double(j == 2)};
    }
  }

  void project(int threads);
  // Clips triangle t against w = near; appends 0, 1 or 2 pieces to `out`.
  void clip(std::uint32_t t, std::vector<ClippedTriangle>& out) const;
  void bin(int threads, bool screen_space);
  // Chunk c's triangles [first, last) into its bins; `count`: the triangle–tile pairs it met
  // (stored while they stay within `limit`).
  void bin_chunk(Chunk& chunk, std::uint32_t first, std::uint32_t last, bool screen_space,
                 std::uint64_t limit, std::uint64_t& count);
};

}  // namespace shadelab
