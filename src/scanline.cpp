#include "shadelab/scanline.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "shadelab/error.h"
#include "shadelab/memory.h"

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

}  // namespace

struct ScanlineCore::Bins {
  const PreparedScene& ps;
  int width, height, k;  // k² samples per pixel
  int tiles_x, tiles_y;
  std::vector<glm::dvec4> screen;  // per vertex: x, y, q = 1/w (valid when w >= near), w
  std::vector<ClippedTriangle> clipped;
  // Per tile, into bin_items; one more at the end. 64-bit: a frame's triangle–tile pairs can
  // number more than 2³² (262,145 triangles that each cover a 4096² image).
  std::vector<std::uint64_t> bin_start;
  std::vector<std::uint32_t> bin_items;  // triangle t, or triangle_count + clipped index
  // bin()'s scratch per chunk of triangles: its bin counts (then write positions) and pieces.
  std::vector<std::vector<std::uint64_t>> counts;
  std::vector<std::vector<ClippedTriangle>> pieces;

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
  void bin(int threads);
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

namespace {

struct TileRange {
  int x0, x1, y0, y1;  // inclusive tile indices; empty when x0 > x1
};

TileRange tiles_touched(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c,
                        int width, int height, int tiles_x, int tiles_y) {
  const double minx = std::min({a.x, b.x, c.x}), maxx = std::max({a.x, b.x, c.x});
  const double miny = std::min({a.y, b.y, c.y}), maxy = std::max({a.y, b.y, c.y});
  if (!(maxx >= 0.0 && minx < width && maxy >= 0.0 && miny < height)) return {1, 0, 1, 0};
  const auto tile = [](double v, int tiles) {
    return std::clamp(int(std::floor(std::clamp(v, 0.0, kGuard) / ScanlineCore::kTileSize)), 0,
                      tiles - 1);
  };
  return {tile(minx, tiles_x), tile(maxx, tiles_x), tile(miny, tiles_y), tile(maxy, tiles_y)};
}

}  // namespace

void ScanlineCore::Bins::bin(int threads) {
  const std::uint32_t nt = std::uint32_t(ps.triangles.size());
  const int ntiles = tiles_x * tiles_y;
  const double near = ps.camera.near;
  // Each thread bins one contiguous range of triangles; bins are then laid out tile by tile,
  // chunk by chunk, so every bin lists its triangles in ascending order whatever the threads.
  const int chunks = std::max(1, threads);
  // Kept from frame to frame (members): sized again, not allocated again.
  counts.resize(chunks);
  for (std::vector<std::uint64_t>& c : counts) c.assign(ntiles, 0);
  pieces.resize(chunks);
  for (std::vector<ClippedTriangle>& p : pieces) p.clear();
  const auto first_of = [&](int c) { return std::uint32_t(std::uint64_t(nt) * c / chunks); };
  const auto needs_clip = [&](std::uint32_t t) {
    const glm::uvec3 tri = ps.triangles[t];
    return screen[tri.x].w < near || screen[tri.y].w < near || screen[tri.z].w < near;
  };
  // Visits every screen triangle of chunk c in order, as f(item, corners): item is the
  // triangle's index, or for a clipped piece the triangle count plus `piece_base` plus its
  // place in the chunk's pieces.
  const auto for_each_piece = [&](int c, std::uint64_t piece_base, auto&& f) {
    std::size_t next = 0;
    for (std::uint32_t t = first_of(c); t < first_of(c + 1); ++t) {
      if (!needs_clip(t)) {
        ScreenVertex v[3];
        corners(t, v);
        f(t, v);
        continue;
      }
      for (; next < pieces[c].size() && pieces[c][next].prim == t; ++next)
        f(std::uint32_t(nt + piece_base + next), pieces[c][next].v);
    }
  };
  const auto add_to = [&](const ScreenVertex v[3], auto&& g) {
    const TileRange r = tiles_touched(v[0], v[1], v[2], width, height, tiles_x, tiles_y);
    for (int ty = r.y0; ty <= r.y1; ++ty)
      for (int tx = r.x0; tx <= r.x1; ++tx) g(ty * tiles_x + tx);
  };

#pragma omp parallel for schedule(static, 1) num_threads(chunks)
  for (int c = 0; c < chunks; ++c) {
    for (std::uint32_t t = first_of(c); t < first_of(c + 1); ++t)
      if (needs_clip(t)) clip(t, pieces[c]);
    for_each_piece(c, 0, [&](std::uint32_t, const ScreenVertex* v) {
      add_to(v, [&](int tile) { ++counts[c][tile]; });
    });
  }

  std::vector<std::uint64_t> piece_base(chunks + 1, 0);
  for (int c = 0; c < chunks; ++c) piece_base[c + 1] = piece_base[c] + pieces[c].size();
  // An item is a triangle's index or the triangle count plus a piece's: both fit 32 bits.
  if (std::uint64_t(nt) + piece_base[chunks] > std::numeric_limits<std::uint32_t>::max())
    throw RunError(
        fmt::format("the scanline core takes fewer than 2³² triangles and clipped "
                    "pieces; this frame has {}",
                    std::uint64_t(nt) + piece_base[chunks]));
  clipped.clear();
  clipped.reserve(piece_base[chunks]);
  for (auto& p : pieces) clipped.insert(clipped.end(), p.begin(), p.end());

  bin_start.assign(ntiles + 1, 0);
  std::uint64_t running = 0;
  for (int tile = 0; tile < ntiles; ++tile) {
    bin_start[tile] = running;
    for (int c = 0; c < chunks; ++c) {
      const std::uint64_t n = counts[c][tile];
      counts[c][tile] = running;  // now: where chunk c writes into this tile's bin
      running += n;
    }
  }
  bin_start[ntiles] = running;
  // The bins' size is known exactly before they are allocated: a frame whose bins cannot fit
  // is refused whole, naming the size, rather than dying half-way.
  const std::uint64_t bytes = running * sizeof(std::uint32_t);
  const std::uint64_t held = bin_items.capacity() * sizeof(std::uint32_t);  // reused if enough
  const std::uint64_t available = available_memory();
  if (bytes > held && bytes > available + held)
    throw RunError(fmt::format(
        "scanline bins need {} ({} triangle–tile pairs over {} tiles); {} of memory is "
        "available (the ray-cast core's memory grows with triangles, not with their pixels)",
        human_bytes(double(bytes)), running, ntiles, human_bytes(double(available))));
  if (bytes > held) {
    bin_items.clear();
    bin_items.shrink_to_fit();  // the last frame's bins go before the new ones come
  }
  bin_items.resize(running);

#pragma omp parallel for schedule(static, 1) num_threads(chunks)
  for (int c = 0; c < chunks; ++c)
    for_each_piece(c, piece_base[c], [&](std::uint32_t item, const ScreenVertex* v) {
      add_to(v, [&](int tile) { bin_items[counts[c][tile]++] = item; });
    });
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
  return int(std::ceil(std::clamp(v, -kGuard, kGuard) * k - 0.5));
}

// One span at one sample a pixel (k = 1), where the span's samples are contiguous: the loop of
// scan_triangle's general case with the same arithmetic (dx = (c + ½)·1 − x4, in double), as a
// vector loop of selects. A function of its own, with restrict pointers, so that it vectorises.
__attribute__((noinline)) void fill_span(std::uint32_t* __restrict prim_out,
                                         float* __restrict b1, float* __restrict b2,
                                         float* __restrict depth, int c0, int c1, double x4,
                                         Attr i4, Attr d, std::uint32_t prim) {
#pragma omp simd
  for (int c = c0; c < c1; ++c) {
    const int j = c - c0;
    const double dx = (c + 0.5) - x4;
    const double q = i4.q + dx * d.q;
    const float a1 = float(i4.a1 + dx * d.a1), a2 = float(i4.a2 + dx * d.a2), fq = float(q);
    const bool nearer = q > double(depth[j]);  // the nearer surface has the larger 1/w
    prim_out[j] = nearer ? prim : prim_out[j];  // selects: the tile is this thread's alone
    b1[j] = nearer ? a1 : b1[j];
    b2[j] = nearer ? a2 : b2[j];
    depth[j] = nearer ? fq : depth[j];
  }
}

template <bool kScreenSpace, bool kCount>
void scan_triangle(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c,
                   std::uint32_t prim, const TileTarget& target) {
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
  if (!(cross != 0.0)) return;  // zero area on screen: it covers no sample (and no ray hits it)
  const bool long_edge_left = cross < 0.0;

  const int k = target.k;
  const Tile& tile = target.tile;
  // Sample rows r with top.y ≤ (r + ½)/k < bot.y: a row through the top vertex is in, through
  // the bottom one out (the top-left rule's "top"); mid.y splits the two short edges alike.
  const int r0 = std::max(first_sample_at_or_after(top.y, k), tile.y0 * k);
  const int r1 = std::min(first_sample_at_or_after(bot.y, k), tile.y1 * k);
  if (r0 >= r1) return;
  const int rmid = first_sample_at_or_after(mid.y, k);
  const Attr at_top = attr_of(top, kScreenSpace), at_mid = attr_of(mid, kScreenSpace),
             at_bot = attr_of(bot, kScreenSpace);
  const Edge long_edge(top, bot, at_top, at_bot);
  // A short edge with no row of its own (mid.y == top.y or bot.y) is never asked for.
  const Edge upper = mid.y > top.y ? Edge(top, mid, at_top, at_mid) : long_edge;
  const Edge lower = bot.y > mid.y ? Edge(mid, bot, at_mid, at_bot) : long_edge;
  // Across a span Ip = I4 + (x − x4)·(I5 − I4)/(x5 − x4): on a plane the last factor is the
  // same on every row, so it is computed once, from the corners.
  const double inv = -1.0 / cross;
  const Attr e1 = at_mid - at_top, e2 = at_bot - at_top;
  const double y1 = mid.y - top.y, y2 = bot.y - top.y;
  const Attr d{(e1.q * y2 - e2.q * y1) * inv, (e1.a1 * y2 - e2.a1 * y1) * inv,
               (e1.a2 * y2 - e2.a2 * y1) * inv};

  const std::ptrdiff_t plane = std::ptrdiff_t(tile.pixels());
  const int spp = k * k;
  const double step = 1.0 / k;
  const TileHits& hits = target.hits;
  for (int r = r0; r < r1; ++r) {
    const double ys = (r + 0.5) * step;
    const Edge& short_edge = r < rmid ? upper : lower;
    const Edge& left = long_edge_left ? long_edge : short_edge;
    const Edge& right = long_edge_left ? short_edge : long_edge;
    const double x4 = left.x(ys), x5 = right.x(ys);
    // Samples with x4 ≤ (c + ½)/k < x5: on a left edge in, on a right edge out.
    const int c0 = std::max(first_sample_at_or_after(x4, k), tile.x0 * k);
    const int c1 = std::min(first_sample_at_or_after(x5, k), tile.x1 * k);
    if (c0 >= c1) continue;
    const Attr i4 = left.attr(ys);
    const int py = r / k, j = r % k;
    // Sample column col is sub-sample i of pixel px; both are stepped, not divided out: the
    // next sub-sample is the next plane, the next pixel's first the next column of plane j·k.
    int px = c0 / k, i = c0 % k;
    std::ptrdiff_t at = std::ptrdiff_t(tile_sample_index(tile, px, py, j * k + i));
    if (!kCount && k == 1) {
      fill_span(hits.prim + at, hits.b1 + at, hits.b2 + at, hits.depth + at, c0, c1, x4, i4, d,
                prim);
      continue;
    }
    const std::ptrdiff_t next_pixel = 1 - std::ptrdiff_t(k - 1) * plane;
    for (int col = c0; col < c1; ++col) {
      if constexpr (kCount)
        ++target.coverage[image_sample_index(target.image_width, spp, px, py, j * k + i)];
      const double dx = (col + 0.5) * step - x4;  // from the column: no drift along a span
      const double q = i4.q + dx * d.q;
      if (q > double(hits.depth[at])) {  // the nearer surface has the larger 1/w
        hits.prim[at] = prim;
        hits.b1[at] = float(i4.a1 + dx * d.a1);
        hits.b2[at] = float(i4.a2 + dx * d.a2);
        hits.depth[at] = float(q);
      }
      if (++i == k)
        i = 0, ++px, at += next_pixel;
      else
        at += plane;
    }
  }
}

}  // namespace

ScanlineCore::ScanlineCore(const PreparedScene& ps, ScanlineOptions options)
    : ps_(ps), bins_(std::make_unique<Bins>(ps)), options_(options) {}
ScanlineCore::~ScanlineCore() = default;

void ScanlineCore::prepare_frame(int threads_requested) {
  const int threads = resolve_threads(threads_requested);
  Bins& bins = *bins_;
  bins.width = ps_.camera.width;
  bins.height = ps_.camera.height;
  bins.k = samples_per_side(ps_.spp);
  bins.tiles_x = (bins.width + kTileSize - 1) / kTileSize;
  bins.tiles_y = (bins.height + kTileSize - 1) / kTileSize;
  bins.project(threads);
  bins.bin(threads);
}

void ScanlineCore::trace_tile(const Tile& tile, TileHits& hits) const {
  const Bins& bins = *bins_;
  const std::uint32_t nt = std::uint32_t(ps_.triangles.size());
  const bool screen_space = options_.screen_space;
  const std::size_t n = tile.pixels() * std::size_t(ps_.spp);
  std::fill(hits.prim, hits.prim + n, kMiss);
  std::fill(hits.depth, hits.depth + n, 0.f);  // depth holds q: 0 is infinitely far
  const TileTarget target{tile, bins.k, bins.width, hits, coverage_};
  const int index = (tile.y0 / kTileSize) * bins.tiles_x + tile.x0 / kTileSize;
  for (std::uint64_t it = bins.bin_start[index]; it < bins.bin_start[index + 1]; ++it) {
    const std::uint32_t id = bins.bin_items[it];
    ScreenVertex v[3];
    std::uint32_t prim;
    if (id < nt) {
      bins.corners(id, v);
      prim = id;
    } else {
      const ClippedTriangle& c = bins.clipped[id - nt];
      v[0] = c.v[0], v[1] = c.v[1], v[2] = c.v[2];
      prim = c.prim;
    }
    if (coverage_) {
      if (screen_space)
        scan_triangle<true, true>(v[0], v[1], v[2], prim, target);
      else
        scan_triangle<false, true>(v[0], v[1], v[2], prim, target);
    } else {
      if (screen_space)
        scan_triangle<true, false>(v[0], v[1], v[2], prim, target);
      else
        scan_triangle<false, false>(v[0], v[1], v[2], prim, target);
    }
  }
  // From 1/w and a/w to the depth and barycentrics the shading core takes: one division per
  // sample that kept a triangle, not one per sample a triangle covered.
  const float perspective = screen_space ? 0.f : 1.f;
#pragma omp simd
  for (std::size_t s = 0; s < n; ++s) {
    const bool hit = hits.prim[s] != kMiss;
    const float w = 1.f / (hit ? hits.depth[s] : 1.f);
    const float scale = perspective * w + (1.f - perspective);
    hits.b1[s] *= scale, hits.b2[s] *= scale;
    hits.depth[s] = hit ? w : std::numeric_limits<float>::infinity();
  }
}

}  // namespace shadelab
