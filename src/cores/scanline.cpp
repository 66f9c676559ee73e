// The scanline core: each tile's binned triangles scan-converted into its hit planes (the
// binning is scanline_bins.cpp's).
#include "cores/scanline.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cores/scanline_internal.h"

namespace shadelab {

using namespace scanline_detail;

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
