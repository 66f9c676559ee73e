#include "cores/scanline.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "base/memory.h"
#include "shadelab/allocator.h"
#include "shadelab/error.h"

namespace shadelab {

namespace {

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

struct TileRange {
  int x0, x1, y0, y1;  // inclusive tile indices
};

// The tiles a screen triangle's bounding box reaches, clamped to the image. False when it
// misses the image.
bool tiles_touched(const ScreenVertex v[3], int width, int height, int tiles_x, int tiles_y,
                   TileRange& r) {
  const double minx = std::min({v[0].x, v[1].x, v[2].x}), maxx = std::max({v[0].x, v[1].x, v[2].x});
  const double miny = std::min({v[0].y, v[1].y, v[2].y}), maxy = std::max({v[0].y, v[1].y, v[2].y});
  if (!(maxx >= 0.0 && minx < width && maxy >= 0.0 && miny < height)) return false;
  const auto tile = [](double c, int tiles) {
    return std::clamp(int(std::floor(std::clamp(c, 0.0, kGuard) / ScanlineCore::kTileSize)), 0,
                      tiles - 1);
  };
  r = {tile(minx, tiles_x), tile(maxx, tiles_x), tile(miny, tiles_y), tile(maxy, tiles_y)};
  return true;
}

}  // namespace

struct ScanlineCore::Bins {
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

void ScanlineCore::Bins::project(int threads) {
  const std::ptrdiff_t n = std::ptrdiff_t(ps.positions.size());
  screen.resize(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const ClipVertex c = to_clip(ps.positions[i]);
    if (c.w >= ps.camera.near) {
      const ScreenVertex s = to_screen(c);
      screen[i] = {s.x, s.y, s.q, c.w};
    } else {
      screen[i] = {0.0, 0.0, 0.0, c.w};
    }
  }
}

void ScanlineCore::Bins::clip(std::uint32_t t, std::vector<ClippedTriangle>& out) const {
  const glm::uvec3 tri = ps.triangles[t];
  const double near = ps.camera.near;
  ClipVertex in[3];
  for (int j = 0; j < 3; ++j) {
    in[j] = to_clip(ps.positions[tri[j]]);
    in[j].b1 = j == 1;
    in[j].b2 = j == 2;
  }
  ClipVertex poly[4];
  int n = 0;
  for (int j = 0; j < 3; ++j) {
    const int jn = (j + 1) % 3;
    const ClipVertex &a = in[j], &b = in[jn];
    const bool a_in = a.w >= near, b_in = b.w >= near;
    if (a_in) poly[n++] = a;
    if (a_in != b_in) {
      // Computed from the endpoint with the lower vertex index, so that the triangle on the
      // other side of this edge computes the very same point: no crack along the cut.
      const bool a_first = tri[j] < tri[jn];
      const ClipVertex &p = a_first ? a : b, &r = a_first ? b : a;
      const double s = (near - p.w) / (r.w - p.w);
      ClipVertex c{p.x + s * (r.x - p.x), p.y + s * (r.y - p.y), near, p.b1 + s * (r.b1 - p.b1),
                   p.b2 + s * (r.b2 - p.b2)};
      poly[n++] = c;
    }
  }
  if (n < 3) return;  // wholly behind the near plane
  ScreenVertex s[4];
  for (int j = 0; j < n; ++j) {
    // A vertex that was not cut is projected exactly as project() projects it.
    s[j] = to_screen(poly[j]);
  }
  out.push_back({{s[0], s[1], s[2]}, t});
  if (n == 4) out.push_back({{s[0], s[2], s[3]}, t});
}

void ScanlineCore::Bins::bin_chunk(Chunk& chunk, std::uint32_t first, std::uint32_t last,
                                   bool screen_space, std::uint64_t limit,
                                   std::uint64_t& count) {
  const double near = ps.camera.near;
  // A set-up is ~250 bytes: written and read back it costs about what setting up the triangle
  // again costs (measured: storing every multi-tile triangle's made a frame of 4M triangles
  // ~15 % slower). So a triangle is set up once for all its tiles when it reaches four or more,
  // and by each tile otherwise.
  const auto shared_set_up = [](const TileRange& r) {
    return (r.x1 - r.x0 + 1) * (r.y1 - r.y0 + 1) >= 4;
  };
  chunk.pieces.clear();
  chunk.setups.clear();
  for (auto& b : chunk.bins) b.clear();
  // Counted here and stored once at the end: the chunks' counts share a cache line, and a
  // count stored at every triangle made two threads' binning slower than one's.
  std::uint64_t pairs = 0;
  const auto add = [&](const ScreenVertex v[3], std::uint32_t prim, std::uint32_t item) {
    TileRange r;
    if (!tiles_touched(v, width, height, tiles_x, tiles_y, r)) return;
    if (shared_set_up(r)) {
      TriangleSetup& s = chunk.setups.emplace_back();
      if (!set_up(v[0], v[1], v[2], prim, k, screen_space, s)) {
        chunk.setups.pop_back();  // covers no sample: binned nowhere
        return;
      }
      item = kSetUp | std::uint32_t(chunk.setups.size() - 1);
    }
    pairs += std::uint64_t(r.x1 - r.x0 + 1) * std::uint64_t(r.y1 - r.y0 + 1);
    if (pairs > limit) return;
    for (int ty = r.y0; ty <= r.y1; ++ty)
      for (int tx = r.x0; tx <= r.x1; ++tx)
        chunk.bins[std::size_t(ty) * tiles_x + tx].push_back(item);
  };
  for (std::uint32_t t = first; t < last; ++t) {
    const glm::uvec3 tri = ps.triangles[t];
    if (screen[tri.x].w >= near && screen[tri.y].w >= near && screen[tri.z].w >= near) {
      ScreenVertex v[3];
      corners(t, v);
      add(v, t, kTriangle | t);
      continue;
    }
    // Crosses the near plane: clipped, its pieces binned in its place.
    const std::size_t before = chunk.pieces.size();
    clip(t, chunk.pieces);
    for (std::size_t i = before; i < chunk.pieces.size(); ++i)
      add(chunk.pieces[i].v, t, kPiece | std::uint32_t(i));
  }
  count = pairs;
}

void ScanlineCore::Bins::bin(int threads, bool screen_space) {
  const std::uint32_t nt = std::uint32_t(ps.triangles.size());
  const int ntiles = tiles_x * tiles_y;
  // Each thread bins one contiguous range of triangles, in order, so every bin lists its
  // triangles in ascending order whatever the threads.
  const int nchunks = std::max(1, threads);
  if (int(chunks.size()) != nchunks || binned_tiles != ntiles) {
    chunks.assign(nchunks, {});
    for (Chunk& c : chunks) c.bins.resize(ntiles);
    binned_tiles = ntiles;
  }
  const auto first_of = [&](int c) { return std::uint32_t(std::uint64_t(nt) * c / nchunks); };
  // The bins may hold as many triangle–tile pairs as they hold already, and a third of the
  // memory there is (a bin that grows needs its old and its new room); a frame with more is
  // refused whole, naming its count, rather than dying half-way. Past the limit the pairs are
  // counted, not stored.
  std::uint64_t held = 0;
  for (const Chunk& c : chunks)
    for (const auto& b : c.bins) held += b.capacity();
  const std::uint64_t limit = held + available_memory() / 3 / sizeof(std::uint32_t);
  std::vector<std::uint64_t> pairs(nchunks, 0);
#pragma omp parallel for schedule(static, 1) num_threads(nchunks)
  for (int c = 0; c < nchunks; ++c)
    bin_chunk(chunks[c], first_of(c), first_of(c + 1), screen_space, limit / nchunks, pairs[c]);

  std::uint64_t total = 0;
  bool over = false;
  for (int c = 0; c < nchunks; ++c) total += pairs[c], over = over || pairs[c] > limit / nchunks;
  if (over) {
    for (Chunk& c : chunks) c = Chunk{};  // what was binned goes
    chunks.clear();
    throw RunError(fmt::format(
        "scanline bins need {} ({} triangle–tile pairs over {} tiles); {} of memory is "
        "available (the ray-cast core's memory grows with triangles, not with their pixels)",
        human_bytes(double(total) * sizeof(std::uint32_t)), total, ntiles,
        human_bytes(double(available_memory()))));
  }
}

namespace {

// What one tile's scan conversion needs.
struct TileTarget {
  Tile tile;
  int k;  // samples per pixel side
  int image_width;
  TileHits hits;  // tiles.h layout; during the pass depth holds q = 1/w, b1, b2 a/w or a
  std::uint32_t* coverage;  // per image sample, or nullptr
};

// A run of one plane's samples along one sample row: n pixels from the one at `prim_out` etc.,
// whose sample columns are col0, col0 + k, …; depth-tested and written a vector at a time, as
// selects (the tile is this thread's alone), with dx = (col + ½)/k − x4 in double from the
// column, as the general loop of scan() computes it. Lanes past n read (and keep) the samples
// after the run: the buffers have a block of kLanes to spare (hits.h). Inlined into functions of
// their own with restrict pointers (fill_span, fill_rows), so that it vectorises.
// kOne: one sample a pixel (k = 1, and the step 1/k is 1 exactly).
template <bool kOne>
__attribute__((always_inline)) inline void span_lanes(std::uint32_t* __restrict prim_out,
                                                      float* __restrict b1, float* __restrict b2,
                                                      float* __restrict depth, int n, int col0,
                                                      int k_any, double x4, const Attr& i4,
                                                      const Attr& d, std::uint32_t prim) {
  const int k = kOne ? 1 : k_any;
  const double step = kOne ? 1.0 : 1.0 / k;
  if (n <= 2) {  // tiny triangles' spans: a vector's set-up costs more than it saves
    for (int j = 0; j < n; ++j) {
      const double dx = (double(col0 + j * k) + 0.5) * step - x4;
      const double q = i4.q + dx * d.q;
      if (q > double(depth[j])) {
        prim_out[j] = prim;
        b1[j] = float(i4.a1 + dx * d.a1);
        b2[j] = float(i4.a2 + dx * d.a2);
        depth[j] = float(q);
      }
    }
    return;
  }
  // Every lane is stored, the kept ones as they were: blended as bits, since a select of the
  // old value becomes a masked store, which on AMD's cores costs several times a plain one.
  using Bits = std::uint32_t __attribute__((may_alias));
  Bits* const b1_bits = reinterpret_cast<Bits*>(b1);
  Bits* const b2_bits = reinterpret_cast<Bits*>(b2);
  Bits* const depth_bits = reinterpret_cast<Bits*>(depth);
  constexpr int kBlock = 8;  // one vector of doubles (AVX-512): short spans are the common case
  // The lanes' columns as doubles, stepped a block at a time: whole numbers and halves, exact,
  // so (column + ½)·step is what it is when computed from an int, and GCC need not build each
  // block's column vector lane by lane from ints.
  const double first = double(col0) + 0.5, block_step = double(kBlock * k);
  double block_first = first;
  for (int p0 = 0; p0 < n; p0 += kBlock, block_first += block_step) {
#pragma omp simd
    for (int l = 0; l < kBlock; ++l) {
      const int j = p0 + l;
      const double dx = (block_first + double(l * k)) * step - x4;
      const double q = i4.q + dx * d.q;
      const float a1 = float(i4.a1 + dx * d.a1), a2 = float(i4.a2 + dx * d.a2), fq = float(q);
      // nearer: the larger 1/w; all ones or none
      const std::uint32_t keep = -std::uint32_t((l < n - p0) & (q > double(depth[j])));
      prim_out[j] = (prim & keep) | (prim_out[j] & ~keep);
      b1_bits[j] = (__builtin_bit_cast(std::uint32_t, a1) & keep) | (b1_bits[j] & ~keep);
      b2_bits[j] = (__builtin_bit_cast(std::uint32_t, a2) & keep) | (b2_bits[j] & ~keep);
      depth_bits[j] = (__builtin_bit_cast(std::uint32_t, fq) & keep) | (depth_bits[j] & ~keep);
    }
  }
}

// One span at k samples a pixel side (scan()).
__attribute__((noinline)) void fill_span(std::uint32_t* __restrict prim_out,
                                         float* __restrict b1, float* __restrict b2,
                                         float* __restrict depth, int n, int col0, int k,
                                         double x4, Attr i4, Attr d, std::uint32_t prim) {
  span_lanes<false>(prim_out, b1, b2, depth, n, col0, k, x4, i4, d, prim);
}

// The rows of scan_one(): for rows r0 + i, i < rows, the span's ends [c0, c1) in the tile, the
// left edge's x4 and attributes (q, a1, a2) — Edge::x and Edge::attr of the long edge and of the
// row's short one, the same operations on the same doubles, lane for lane. The edges' fields are
// taken as values: selects of values vectorise, selects of places do not.
struct RowSpans {
  static constexpr int kRows = ScanlineCore::kTileSize;
  alignas(64) double x4[kRows], q[kRows], a1[kRows], a2[kRows];
  alignas(64) int c0[kRows], c1[kRows];
};
template <bool kLongLeft>
void row_spans(const TriangleSetup& t, int r0, int rows, int x_first, int x_end, RowSpans& out) {
  const Edge &u = t.upper, &lo = t.lower, &l = t.long_edge;
  const double ux0 = u.x0, uy0 = u.y0, us = u.slope, lox0 = lo.x0, loy0 = lo.y0, los = lo.slope;
  const double lx0 = l.x0, ly0 = l.y0, ls = l.slope;
  // The left edge's attributes: the long edge's, or the short edges' to choose from per row.
  const Attr ua = kLongLeft ? l.a0 : u.a0, uda = kLongLeft ? l.da_dy : u.da_dy;
  const Attr loa = kLongLeft ? l.a0 : lo.a0, loda = kLongLeft ? l.da_dy : lo.da_dy;
  const int rmid = t.rmid;
#pragma omp simd
  for (int i = 0; i < rows; ++i) {
    const double ys = (r0 + i) + 0.5;
    const bool upper = r0 + i < rmid;  // the short edge of this row
    const double sy0 = upper ? uy0 : loy0;
    const double xs = (upper ? ux0 : lox0) + (ys - sy0) * (upper ? us : los);
    const double xl = lx0 + (ys - ly0) * ls;
    const double left_x = kLongLeft ? xl : xs, right_x = kLongLeft ? xs : xl;
    const double dy = ys - (kLongLeft ? ly0 : sy0);
    out.x4[i] = left_x;
    out.q[i] = (upper ? ua.q : loa.q) + (upper ? uda.q : loda.q) * dy;
    out.a1[i] = (upper ? ua.a1 : loa.a1) + (upper ? uda.a1 : loda.a1) * dy;
    out.a2[i] = (upper ? ua.a2 : loa.a2) + (upper ? uda.a2 : loda.a2) * dy;
    out.c0[i] = std::max(first_sample_at_or_after(left_x, 1), x_first);
    out.c1[i] = std::min(first_sample_at_or_after(right_x, 1), x_end);
  }
}

// The spans of row_spans() at one sample a pixel, into the tile's sample plane: one call for all
// of a triangle's rows in the tile.
__attribute__((noinline)) void fill_rows(std::uint32_t* __restrict prim, float* __restrict b1,
                                         float* __restrict b2, float* __restrict depth,
                                         const Tile& tile, int r0, int rows, const RowSpans& s,
                                         const Attr& d, std::uint32_t triangle) {
  for (int i = 0; i < rows; ++i) {
    if (s.c0[i] >= s.c1[i]) continue;
    const std::size_t at = tile_sample_index(tile, s.c0[i], r0 + i, 0);
    span_lanes<true>(prim + at, b1 + at, b2 + at, depth + at, s.c1[i] - s.c0[i], s.c0[i], 1,
                     s.x4[i], Attr{s.q[i], s.a1[i], s.a2[i]}, d, triangle);
  }
}

// scan() at one sample a pixel, over the rows of one tile: the rows' spans in one vector loop
// (row_spans), then each span filled.
void scan_one(const TriangleSetup& t, const TileTarget& target) {
  const Tile& tile = target.tile;
  const int r0 = std::max(t.r0, tile.y0), rows = std::min(t.r1, tile.y1) - r0;
  if (rows <= 0) return;
  RowSpans s;
  if (t.long_edge_left)
    row_spans<true>(t, r0, rows, tile.x0, tile.x1, s);
  else
    row_spans<false>(t, r0, rows, tile.x0, tile.x1, s);
  const TileHits& h = target.hits;
  fill_rows(h.prim, h.b1, h.b2, h.depth, tile, r0, rows, s, t.d, t.prim);
}

// Scan-converts a set-up triangle over one tile: its sample rows in the tile, each row's span
// between the edge intercepts x4 and x5 (samples with x4 ≤ (c + ½)/k < x5: on a left edge in,
// on a right edge out), the attributes from the left edge's (I4) across the span (Ip).
template <bool kCount>
void scan(const TriangleSetup& t, const TileTarget& target) {
  const int k = target.k;
  const Tile& tile = target.tile;
  const int r0 = std::max(t.r0, tile.y0 * k), r1 = std::min(t.r1, tile.y1 * k);
  const std::ptrdiff_t plane = std::ptrdiff_t(tile.pixels());
  const int spp = k * k;
  const double step = 1.0 / k;
  const TileHits& hits = target.hits;
  for (int r = r0; r < r1; ++r) {
    const double ys = (r + 0.5) * step;
    const Edge& short_edge = r < t.rmid ? t.upper : t.lower;
    const Edge& left = t.long_edge_left ? t.long_edge : short_edge;
    const Edge& right = t.long_edge_left ? short_edge : t.long_edge;
    const double x4 = left.x(ys), x5 = right.x(ys);
    const int c0 = std::max(first_sample_at_or_after(x4, k), tile.x0 * k);
    const int c1 = std::min(first_sample_at_or_after(x5, k), tile.x1 * k);
    if (c0 >= c1) continue;
    const Attr i4 = left.attr(ys);
    const int py = r / k, j = r % k;
    if constexpr (!kCount) {
      // Sub-column i of the row's pixels is one plane's run: pixels [pa, pb).
      for (int i = 0; i < k; ++i) {
        const int pa = (c0 - i + k - 1) / k, pb = (c1 - i + k - 1) / k;
        if (pa >= pb) continue;
        const std::size_t at = tile_sample_index(tile, pa, py, j * k + i);
        fill_span(hits.prim + at, hits.b1 + at, hits.b2 + at, hits.depth + at, pb - pa,
                  pa * k + i, k, x4, i4, t.d, t.prim);
      }
    } else {
      // Counting every covered sample (tests): one sample at a time. Sample column col is
      // sub-sample i of pixel px; both are stepped: the next sub-sample is the next plane, the
      // next pixel's first the next column of plane j·k.
      int px = c0 / k, i = c0 % k;
      std::ptrdiff_t at = std::ptrdiff_t(tile_sample_index(tile, px, py, j * k + i));
      const std::ptrdiff_t next_pixel = 1 - std::ptrdiff_t(k - 1) * plane;
      for (int col = c0; col < c1; ++col) {
        ++target.coverage[image_sample_index(target.image_width, spp, px, py, j * k + i)];
        const double dx = (col + 0.5) * step - x4;  // from the column: no drift along a span
        const double q = i4.q + dx * t.d.q;
        if (q > double(hits.depth[at])) {
          hits.prim[at] = t.prim;
          hits.b1[at] = float(i4.a1 + dx * t.d.a1);
          hits.b2[at] = float(i4.a2 + dx * t.d.a2);
          hits.depth[at] = float(q);
        }
        if (++i == k)
          i = 0, ++px, at += next_pixel;
        else
          at += plane;
      }
    }
  }
}

}  // namespace

ScanlineCore::ScanlineCore(const PreparedScene& ps, ScanlineOptions options)
    : ps_(ps), bins_(std::make_unique<Bins>(ps)), options_(options) {
  if (ps.lighting.shadow_lights > 0)
    shadow_maps_ = std::make_unique<ShadowMaps>(ps, ps.shadow_maps);
}

void ScanlineCore::shadow_tile(const Tile& tile, TileHits& hits) const {
  if (shadow_maps_) shadow_maps_->look_up(tile, hits);
}
ScanlineCore::~ScanlineCore() = default;

void ScanlineCore::begin_frame(int threads_requested) {
  const int threads = resolve_threads(threads_requested);
  if (shadow_maps_) shadow_maps_->render(threads);
  Bins& bins = *bins_;
  bins.width = ps_.camera.width;
  bins.height = ps_.camera.height;
  bins.k = samples_per_side(ps_.spp);
  bins.tiles_x = tiles_across(bins.width, kTileSize);
  bins.tiles_y = tiles_across(bins.height, kTileSize);
  bins.project(threads);
  bins.bin(threads, options_.screen_space);
}

void ScanlineCore::trace_tile(const Tile& tile, TileHits& hits) const {
  const Bins& bins = *bins_;
  const bool screen_space = options_.screen_space;
  const std::size_t n = tile.pixels() * std::size_t(ps_.spp);
  const std::size_t index = tile_index(tile, bins.width, kTileSize);
  const bool empty = std::all_of(bins.chunks.begin(), bins.chunks.end(),
                                 [&](const Bins::Chunk& c) { return c.bins[index].empty(); });
  std::fill(hits.prim, hits.prim + n, kMiss);
  if (empty) {  // no triangle reaches the tile: every sample a miss, as the last pass makes it
    std::fill(hits.b1, hits.b1 + n, 0.f);
    std::fill(hits.b2, hits.b2 + n, 0.f);
    std::fill(hits.depth, hits.depth + n, std::numeric_limits<float>::infinity());
    return;
  }
  std::fill(hits.depth, hits.depth + n, 0.f);  // depth holds q: 0 is infinitely far
  const TileTarget target{tile, bins.k, bins.width, hits, coverage_};
  for (const Bins::Chunk& chunk : bins.chunks)
    for (const std::uint32_t item : chunk.bins[index]) {
      const std::uint32_t i = item & ~Bins::kKind;
      TriangleSetup own;
      const TriangleSetup* t = &own;
      switch (item & Bins::kKind) {
        case Bins::kSetUp:
          t = &chunk.setups[i];
          break;
        case Bins::kTriangle: {
          ScreenVertex v[3];
          bins.corners(i, v);
          if (!set_up(v[0], v[1], v[2], i, bins.k, screen_space, own)) continue;
          break;
        }
        default: {
          const ClippedTriangle& c = chunk.pieces[i];
          if (!set_up(c.v[0], c.v[1], c.v[2], c.prim, bins.k, screen_space, own)) continue;
        }
      }
      if (coverage_)
        scan<true>(*t, target);
      else if (bins.k == 1)
        scan_one(*t, target);
      else
        scan<false>(*t, target);
    }
  // From 1/w and a/w to the depth and barycentrics the shading core takes: one division per
  // sample that kept a triangle, not one per sample a triangle covered.
  const float perspective = screen_space ? 0.f : 1.f;
#pragma omp simd
  for (std::size_t s = 0; s < n; ++s) {
    const bool hit = hits.prim[s] != kMiss;
    const float w = 1.f / (hit ? hits.depth[s] : 1.f);
    const float scale = perspective * w + (1.f - perspective);
    hits.b1[s] = hit ? hits.b1[s] * scale : 0.f;  // a miss: b1 = b2 = 0 (hits.h)
    hits.b2[s] = hit ? hits.b2[s] * scale : 0.f;
    hits.depth[s] = hit ? w : std::numeric_limits<float>::infinity();
  }
}

}  // namespace shadelab
