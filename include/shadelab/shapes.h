// Generated shapes, in object space, y up. Each but the terrain carries its exact surface
// normals (normals = "exact"); each is welded, so neighbouring faces share vertices.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/mesh.h"

namespace shadelab {

// A cubic curve with a radius at each control point: a uniform cubic B-spline (spans of four
// consecutive points, n − 3 of them) or a piecewise cubic Bézier (spans of four points sharing
// their ends, (n − 1) / 3 of them). The radius follows the same basis as the position.
struct CubicCurve {
  std::vector<glm::dvec4> points;  // x, y, z and the radius
  bool bezier = false;

  int spans() const;
  // At u in [0, spans()]: the centre c, c′ and c″, the radius r and r′ (d/du).
  void eval(double u, glm::dvec3& c, glm::dvec3& d1, glm::dvec3& d2, double& r,
            double& dr) const;
  // The swept tube's exact unit normal at point p of the circle at u (in the plane normal to
  // c′(u), of radius r(u)): normalize(|c′|(1 − r·n·κ) n − r′ T), n the unit direction from c to p,
  // T = c′/|c′|, κ the curvature vector — ∂S/∂φ × ∂S/∂u of S(u, φ) = c + r·n(u, φ), for any
  // rotation-minimising frame.
  glm::dvec3 normal(double u, const glm::dvec3& p) const;
  // The unit tangent c′/|c′| at u; where c′ vanishes (a Bézier end whose handle is its end
  // point, a cusp) its limit, the tangent just inside the curve, and (1, 0, 0) on a curve that
  // is one point.
  glm::dvec3 tangent(double u) const;
  // eval() at one u, kept: what tangent() and normal() take from it, for the many points of one
  // circle (the tessellation's ring) without evaluating the curve again for each.
  struct Point {
    glm::dvec3 c, d1, d2;
    double r, dr;
  };
  Point at(double u) const;
  // tangent(u) and normal(u, p) from the Point at regular_u(u).
  static glm::dvec3 tangent(const Point& e);
  static glm::dvec3 normal(const Point& e, const glm::dvec3& p);
  // u itself where c′(u) ≠ 0, else the nearest u inside the curve where it is not (the limit
  // normal() and tangent() take there).
  double regular_u(double u) const;
  // The same control polygon's curve in the other basis: B-spline spans converted to Bézier
  // spans (each span's four Bézier points from its four B-spline points), the same curve.
  CubicCurve as_bezier() const;
};

// The true surface behind a generated shape, for the reference core and for re-tessellating.
struct AnalyticShape {
  enum class Kind { None, Sphere, Torus, Plane, Cube, Teapot, Curve };  // None: a mesh, terrain
  Kind kind = Kind::None;
  double radius = 1.0;               // sphere
  double major = 1.0, minor = 0.25;  // torus
  double size = 1.0;                 // plane, cube
  int stacks = 32, slices = 64;      // sphere
  int segments = 64, sides = 32;     // torus
  int subdivisions = 1;              // plane
  int tessellation = 8;              // teapot
  CubicCurve curve;                  // curve: segments a span, sides around
};

// The shape's mesh for its current parameters.
Mesh tessellate(const AnalyticShape& shape);

// Every name an object's `shape` (and a morph's `morph_to = { shape = … }`) may give, in the
// scene format's order.
inline const std::vector<std::string>& shape_names() {
  static const std::vector<std::string> names = {"sphere", "torus",   "plane", "cube",
                                                 "teapot", "terrain", "curve"};
  return names;
}
// A UV sphere about the origin: `stacks` bands from pole to pole, `slices` around y.
// stacks >= 2, slices >= 3; 2·slices·(stacks − 1) triangles.
Mesh make_sphere(double radius, int stacks, int slices);
// A torus about the y axis: `segments` around the axis, `sides` around the tube.
Mesh make_torus(double major, double minor, int segments, int sides);
// A square of side `size` in the xz-plane, normal +y, cut into subdivisions² quads.
Mesh make_plane(double size, int subdivisions);
// An axis-aligned cube of edge `size` about the origin.
Mesh make_cube(double size);
// Fractal midpoint-displacement terrain over a square of side `size` in the xz-plane:
// (2^levels + 1)² vertices; each level's displacement is `roughness` times the last.
Mesh make_terrain(double size, int levels, double roughness, std::uint64_t seed);

// The tube swept by a circle of radius r(u) in the plane normal to the curve (no caps): rings
// at `segments` steps a span, `sides` vertices a ring on a rotation-minimising frame (double
// reflection), the curve's exact normals. With `ring_u`, each vertex's curve parameter.
Mesh make_curve(const CubicCurve& curve, int segments, int sides,
                std::vector<double>* ring_u = nullptr);

// Newell's teapot: bicubic Bézier patches (scenes/teapot.bpt, compiled in), turned y-up.
struct BezierPatch {
  std::array<glm::dvec3, 16> p;  // control points, row-major: p[4·i + j], i along u, j along v
  glm::dvec3 eval(double u, double v) const;
  // ∂S/∂u and ∂S/∂v, exactly.
  void derivatives(double u, double v, glm::dvec3& su, glm::dvec3& sv) const;
  // The unit surface normal ∂S/∂u × ∂S/∂v, with its limit where a collapsed control row makes
  // the derivatives vanish (the lid's top, the bottom's centre).
  glm::dvec3 normal(double u, double v) const;
};
// Parses the .bpt format (patch count; per patch "3 3" and 16 points). Throws InputError.
std::vector<BezierPatch> parse_bpt(const std::string& text, const std::string& name);
// The compiled-in teapot, turned y-up: (x, y, z) → (x, z, −y), with outward Su × Sv.
const std::vector<BezierPatch>& teapot_patches();
// Each patch as a tessellation × tessellation grid of quads.
Mesh make_teapot(int tessellation);

// The resolution `shadelab sweep --tessellation t` gives a shape (sphere: stacks t, slices 2t;
// torus: sides t, segments 2t; teapot: t; plane: subdivisions t). Returns false, and leaves the
// shape, for a cube (its faces are its whole truth) and for no shape.
bool set_resolution(AnalyticShape& shape, int t);
// The triangles tessellate(shape) makes at most (before degenerate ones are dropped).
double shape_triangles(const AnalyticShape& shape);

}  // namespace shadelab
