// The scanline core's binning: each frame's vertices projected, the triangles that cross the
// near plane clipped, and every triangle listed in the bins of the tiles it reaches.
#include "cores/scanline_internal.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "base/memory.h"
#include "shadelab/error.h"

namespace shadelab {

using namespace scanline_detail;

namespace {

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

}  // namespace shadelab
