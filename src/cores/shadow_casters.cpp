#include "cores/shadow_casters.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "base/parallel.h"

namespace shadelab {

namespace {

// The plane n·p = d (n a unit vector).
struct Plane {
  glm::dvec3 n;
  double d;
};

// A triangle corner of the prepared geometry, in double.
glm::dvec3 corner(const PreparedGeometry& g, std::uint32_t t, int j) {
  return glm::dvec3(g.positions[g.triangles[t][j]]);
}

// The plane every corner of object o lies in, within `tol` of it (the plane of its first
// triangle that has an area); false where they do not, or none has an area.
bool object_plane(const PreparedGeometry& g, std::size_t o, double tol, Plane& out) {
  const std::uint32_t first = g.object_first[o], last = g.object_first[o + 1];
  std::uint32_t t = first;
  glm::dvec3 n(0.0);
  for (; t < last; ++t) {
    n = glm::cross(corner(g, t, 1) - corner(g, t, 0), corner(g, t, 2) - corner(g, t, 0));
    if (glm::length(n) > 0.0) break;
  }
  if (t == last) return false;
  n = glm::normalize(n);
  const double d = glm::dot(n, corner(g, t, 0));
  for (t = first; t < last; ++t)
    for (int j = 0; j < 3; ++j)
      if (!(std::abs(glm::dot(n, corner(g, t, j)) - d) <= tol)) return false;
  out = {n, d};
  return true;
}

// Per object, the box of its triangles' corners.
std::vector<Bounds> object_boxes(const PreparedGeometry& g) {
  std::vector<Bounds> boxes(g.objects);
  for (std::size_t o = 0; o < g.objects; ++o)
    for (std::uint32_t t = g.object_first[o]; t < g.object_first[o + 1]; ++t)
      for (int j = 0; j < 3; ++j) {
        const glm::vec3 p = g.positions[g.triangles[t][j]];
        boxes[o].lo = glm::min(boxes[o].lo, p), boxes[o].hi = glm::max(boxes[o].hi, p);
      }
  return boxes;
}

// Whether every corner of object q lies on the side `side` (±1) of plane p or within `tol` of
// it: its box's eight corners first, then, where the box straddles the plane, each corner.
bool on_side(const PreparedGeometry& g, std::size_t q, const Bounds& box, const Plane& p,
             double side, double tol) {
  if (g.object_first[q] == g.object_first[q + 1]) return true;
  const auto above = [&](const glm::dvec3& c) { return side * (glm::dot(p.n, c) - p.d) >= -tol; };
  bool box_above = true;
  for (int k = 0; k < 8 && box_above; ++k)
    box_above = above(glm::dvec3(k & 1 ? box.hi.x : box.lo.x, k & 2 ? box.hi.y : box.lo.y,
                                 k & 4 ? box.hi.z : box.lo.z));
  if (box_above) return true;
  for (std::uint32_t t = g.object_first[q]; t < g.object_first[q + 1]; ++t)
    for (int j = 0; j < 3; ++j)
      if (!above(corner(g, t, j))) return false;
  return true;
}

// The scene's largest coordinate or extent, the scale of its float rounding.
double scene_reach(const PreparedGeometry& g) {
  const Bounds all = bounds_of(g.positions);
  const glm::vec3 reach = glm::max(glm::abs(all.lo), glm::abs(all.hi));
  return std::max({double(reach.x), double(reach.y), double(reach.z),
                   double(glm::length(all.hi - all.lo))});
}

}  // namespace

namespace {

// receiver_ball's arithmetic over lanes k of a block, from each triangle's corners (a, b, c)
// and, where kLifted, its corner normals n: written out on plain doubles, in glm's order of
// operations, so that the loop vectorises.
template <bool kLifted>
void balls_of(const PreparedScene& ps, std::size_t first, int count, ReceiverBalls& out) {
  const glm::uvec3* tri = ps.triangles.data() + first;
  const glm::vec3* P = ps.positions.data();
  const glm::vec3* N = kLifted ? ps.cache.corner_normal.data() + 3 * first : nullptr;
  const auto square = [](double x, double y, double z) { return x * x + y * y + z * z; };
#pragma omp simd
  for (int k = 0; k < count; ++k) {
    const glm::uvec3 v = tri[k];
    const double ax = P[v.x].x, ay = P[v.x].y, az = P[v.x].z;
    const double bx = P[v.y].x, by = P[v.y].y, bz = P[v.y].z;
    const double cx = P[v.z].x, cy = P[v.z].y, cz = P[v.z].z;
    const double mx = (ax + bx + cx) / 3.0, my = (ay + by + cy) / 3.0, mz = (az + bz + cz) / 3.0;
    // The longest of three lengths as the root of the largest square: one root, the same double
    // (the root is monotonic and correctly rounded).
    const double reach = std::sqrt(
        std::max(std::max(square(ax - mx, ay - my, az - mz), square(bx - mx, by - my, bz - mz)),
                 square(cx - mx, cy - my, cz - mz)));
    double lift = 0.0;
    if constexpr (kLifted) {
      const double ex = bx - ax, ey = by - ay, ez = bz - az;  // b − a
      const double fx = cx - ax, fy = cy - ay, fz = cz - az;  // c − a
      const double edge =
          std::sqrt(std::max(std::max(square(ex, ey, ez), square(cx - bx, cy - by, cz - bz)),
                             square(ax - cx, ay - cy, az - cz)));
      const double gx = ey * fz - fy * ez, gy = ez * fx - fz * ex, gz = ex * fy - fx * ey;
      const double len = std::sqrt(square(gx, gy, gz));
      const bool area = len > 0.0;  // n·u = 0 where len = 0
      const double ux = area ? gx / len : 0.0, uy = area ? gy / len : 0.0,
                   uz = area ? gz / len : 0.0;
      double across = 0.0;  // the largest square of a corner normal's part across the plane
      for (int j = 0; j < 3; ++j) {
        const glm::vec3 n = N[3 * k + j];
        const double nx = n.x, ny = n.y, nz = n.z;
        const double d = nx * ux + ny * uy + nz * uz;
        across = std::max(across, square(nx - d * ux, ny - d * uy, nz - d * uz));
      }
      lift = edge * std::sqrt(across);
    }
    const double rounding =
        1e-6 * std::max(std::max(std::abs(mx), std::abs(my)), std::max(std::abs(mz), reach));
    out.x[k] = mx, out.y[k] = my, out.z[k] = mz, out.r[k] = reach + lift + rounding;
  }
}

}  // namespace

void receiver_balls(const PreparedScene& ps, std::size_t first, int count, ReceiverBalls& out) {
  // Gouraud and Phong lift a sample off its triangle (shadow_lanes: where the corner normals
  // are).
  if (ps.cache.corner_normal.empty())
    balls_of<false>(ps, first, count, out);
  else
    balls_of<true>(ps, first, count, out);
}

Ball receiver_ball(const PreparedScene& ps, std::size_t t) {
  ReceiverBalls b;
  receiver_balls(ps, t, 1, b);
  return {glm::dvec3(b.x[0], b.y[0], b.z[0]), b.r[0]};
}

std::vector<std::vector<char>> shadow_casters(const PreparedScene& ps) {
  const Lighting& lighting = ps.lighting;
  std::vector<std::vector<char>> casts(std::size_t(lighting.shadow_lights),
                                       std::vector<char>(ps.objects, 1));
  if (lighting.shadow_lights == 0 || ps.triangles.empty()) return casts;
  // The plane's tolerance: float's rounding of the camera-relative corners, with a margin
  // (10⁻⁶ of the scene's largest coordinate or extent).
  const double tol = 1e-6 * scene_reach(ps);
  std::vector<Bounds> boxes;
  int tested = 0;
  for (std::size_t o = 0; o < ps.objects && tested < kPlanesTested; ++o) {
    Plane p;
    if (!object_plane(ps, o, tol, p)) continue;
    ++tested;
    if (boxes.empty()) boxes = object_boxes(ps);
    for (const Light& l : lighting.lights) {
      if (!l.shadows) continue;
      // The light's side of the plane (a directional light's: the side it shines from).
      const double s = l.directional ? glm::dot(p.n, glm::dvec3(l.to_light))
                                     : glm::dot(p.n, glm::dvec3(l.position)) - p.d;
      if (!(std::abs(s) > (l.directional ? 1e-6 : tol))) continue;  // in the plane: it casts
      bool behind = false;
      for (std::size_t q = 0; q < ps.objects && !behind; ++q)
        behind = q != o && !on_side(ps, q, boxes[q], p, s > 0 ? 1.0 : -1.0, tol);
      if (!behind) casts[std::size_t(l.shadow_index)][o] = 0;
    }
  }
  return casts;
}

namespace {

// Whether a segment from a point of ball t to light l may meet ball k (its casters'): for a
// point light, the cones from the light round the two balls overlap and k is not wholly beyond
// t; for a directional light, k's cylinder along the light's direction, from t towards the
// light, meets t. Conservative: true where the light is inside either ball.
bool may_block(const Light& l, const Ball& t, const Ball& k) {
  if (l.directional) {
    const glm::dvec3 u = glm::normalize(glm::dvec3(l.to_light)), w = k.c - t.c;
    const double along = glm::dot(w, u);
    return along >= -(k.r + t.r) && glm::length(w - along * u) <= k.r + t.r;
  }
  const glm::dvec3 p(l.position), to_k = k.c - p, to_t = t.c - p;
  const double dk = glm::length(to_k), dt = glm::length(to_t);
  if (dk <= k.r || dt <= t.r) return true;
  if (dk - k.r > dt + t.r) return false;  // the casters all beyond the triangle's ball
  const double cos_angle = std::clamp(glm::dot(to_k, to_t) / (dk * dt), -1.0, 1.0);
  return std::acos(cos_angle) <= std::asin(k.r / dk) + std::asin(t.r / dt) + 1e-9;
}

}  // namespace

std::vector<char> unshadowed_triangles(const PreparedScene& ps,
                                       const std::vector<std::vector<char>>& casts, int threads) {
  if (casts.empty() || std::any_of(casts.begin(), casts.end(), [](const std::vector<char>& c) {
        return std::all_of(c.begin(), c.end(), [](char x) { return x != 0; });
      }))
    return {};
  // Per light, the ball round its casters' box, grown by 10⁻⁵ of the scene's reach: an
  // occlusion ray's offset off its point (ShadowLanes::kShadowOffset, 1.5·10⁻⁵ of the point's
  // largest coordinate) and some hundred times float's rounding of a hit.
  const double grow = 2e-5 * scene_reach(ps);
  const std::vector<Bounds> boxes = object_boxes(ps);
  std::vector<Ball> casters(casts.size(), Ball{glm::dvec3(0.0), -1.0});
  for (std::size_t l = 0; l < casts.size(); ++l) {
    Bounds b;
    for (std::size_t o = 0; o < ps.objects; ++o)
      if (casts[l][o]) b.add(boxes[o]);
    if (b.lo.x <= b.hi.x) {
      const glm::dvec3 lo(b.lo), hi(b.hi);
      casters[l] = {0.5 * (lo + hi), 0.5 * glm::length(hi - lo) + grow};
    }
  }
  std::vector<int> object_of(ps.triangles.size());
  for (std::size_t o = 0; o < ps.objects; ++o)
    std::fill(object_of.begin() + ps.object_first[o], object_of.begin() + ps.object_first[o + 1],
              int(o));
  const std::size_t nt = ps.triangles.size();
  std::vector<char> lit(nt, 0);
  // The balls a block of triangles at a time (receiver_balls), as find_windows makes them.
  parallel_for(threads, std::ptrdiff_t((nt + kBallBlock - 1) / kBallBlock), [&](std::ptrdiff_t b) {
    const std::size_t start = std::size_t(b) * kBallBlock;
    const int count = int(std::min<std::size_t>(kBallBlock, nt - start));
    ReceiverBalls balls;
    receiver_balls(ps, start, count, balls);
    for (int k = 0; k < count; ++k) {
      const std::size_t i = start + std::size_t(k);
      const Ball t{glm::dvec3(balls.x[k], balls.y[k], balls.z[k]), balls.r[k] + grow};
      bool blocked = false;
      for (const Light& l : ps.lighting.lights) {
        if (!l.shadows || blocked) continue;
        const std::size_t s = std::size_t(l.shadow_index);
        blocked = casts[s][std::size_t(object_of[i])] ||
                  (casters[s].r >= 0.0 && may_block(l, t, casters[s]));
      }
      lit[i] = !blocked;
    }
  });
  return lit;
}

}  // namespace shadelab
