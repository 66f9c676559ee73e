#include "cores/shadow_casters.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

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

}  // namespace shadelab
