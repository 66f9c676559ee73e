// Newell's teapot as bicubic Bézier patches: parsing, evaluation, exact normals, tessellation.
#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "kTeapotPatches.h"
#include "scene/shape_finish.h"
#include "shadelab/error.h"
#include "shadelab/shapes.h"

namespace shadelab {

namespace {

// Cubic Bernstein basis and its first derivative at t.
void bernstein(double t, double b[4], double db[4]) {
  const double s = 1.0 - t;
  b[0] = s * s * s;
  b[1] = 3.0 * t * s * s;
  b[2] = 3.0 * t * t * s;
  b[3] = t * t * t;
  db[0] = -3.0 * s * s;
  db[1] = 3.0 * s * s - 6.0 * t * s;
  db[2] = 6.0 * t * s - 3.0 * t * t;
  db[3] = 3.0 * t * t;
}

// A derivative shorter than this, relative to the patch's size, has vanished: the patch edge
// collapsed to a point. (The teapot's control points are given to 3 decimals, ~1e-3 of its size;
// a genuine derivative is never near 1e-9 of it.)
constexpr double kVanishing = 1e-9;

}  // namespace

glm::dvec3 BezierPatch::eval(double u, double v) const {
  double bu[4], dbu[4], bv[4], dbv[4];
  bernstein(u, bu, dbu);
  bernstein(v, bv, dbv);
  glm::dvec3 s(0.0);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) s += bu[i] * bv[j] * p[4 * i + j];
  return s;
}

void BezierPatch::derivatives(double u, double v, glm::dvec3& su, glm::dvec3& sv) const {
  double bu[4], dbu[4], bv[4], dbv[4];
  bernstein(u, bu, dbu);
  bernstein(v, bv, dbv);
  su = sv = glm::dvec3(0.0);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      su += dbu[i] * bv[j] * p[4 * i + j];
      sv += bu[i] * dbv[j] * p[4 * i + j];
    }
}

glm::dvec3 BezierPatch::normal(double u, double v) const {
  glm::dvec3 su, sv;
  derivatives(u, v, su, sv);
  double bu[4], dbu[4], bv[4], dbv[4];
  bernstein(u, bu, dbu);
  bernstein(v, bv, dbv);
  glm::dvec3 suv(0.0);
  double extent = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      suv += dbu[i] * dbv[j] * p[4 * i + j];
      extent = std::max(extent, glm::length(p[4 * i + j] - p[0]));
    }
  const double tiny = kVanishing * extent;
  glm::dvec3 n = glm::cross(su, sv);
  // Where a row of control points collapses, one derivative vanishes along that edge, and
  // Su × Sv → 0. Near the edge Sv ≈ (u − u0)·Suv (or Su ≈ (v − v0)·Suv), so the limit of the
  // normal's direction is Su × Suv (or Suv × Sv): the normal the surface has from inside.
  if (glm::length(sv) < tiny)
    n = glm::cross(su, suv) * (u < 0.5 ? 1.0 : -1.0);
  else if (glm::length(su) < tiny)
    n = glm::cross(suv, sv) * (v < 0.5 ? 1.0 : -1.0);
  const double len = glm::length(n);
  if (len > 0.0) return n / len;
  // No first-order limit (not met on the teapot): the normal a step inside the patch.
  return normal(0.5 + (u - 0.5) * (1.0 - 1e-6), 0.5 + (v - 0.5) * (1.0 - 1e-6));
}

std::vector<BezierPatch> parse_bpt(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  int count = 0;
  if (!(in >> count) || count <= 0 || count > 100000)
    throw InputError(fmt::format("{}: expected a patch count", name));
  std::vector<BezierPatch> patches(count);
  for (int k = 0; k < count; ++k) {
    int du = 0, dv = 0;
    if (!(in >> du >> dv) || du != 3 || dv != 3)
      throw InputError(fmt::format("{}: patch {}: expected degrees '3 3'", name, k));
    for (auto& q : patches[k].p)
      if (!(in >> q.x >> q.y >> q.z))
        throw InputError(fmt::format("{}: patch {}: expected 16 control points", name, k));
  }
  return patches;
}

const std::vector<BezierPatch>& teapot_patches() {
  static const std::vector<BezierPatch> patches = [] {
    std::vector<BezierPatch> ps = parse_bpt(kTeapotPatches, "scenes/teapot.bpt");
    for (auto& patch : ps) {
      for (auto& q : patch.p) q = glm::dvec3(q.x, q.z, -q.y);  // z-up → y-up, a rotation
      // Newell's patches are ordered so that Su × Sv points into the teapot; swapping u and v
      // (transposing the control grid) makes it point out.
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) std::swap(patch.p[4 * i + j], patch.p[4 * j + i]);
    }
    return ps;
  }();
  return patches;
}

Mesh make_teapot(int tessellation) {
  const int n = tessellation;
  Mesh m;
  for (const BezierPatch& patch : teapot_patches()) {
    const std::uint32_t base = std::uint32_t(m.positions.size());
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) {
        const double u = double(i) / n, v = double(j) / n;
        m.positions.emplace_back(patch.eval(u, v));
        m.normals.emplace_back(patch.normal(u, v));
      }
    const auto at = [&](int i, int j) { return base + std::uint32_t(i * (n + 1) + j); };
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const std::uint32_t q[4] = {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
        m.add_polygon(q, 4);
      }
  }
  return finish_shape(std::move(m));  // welds the patch seams
}

}  // namespace shadelab
