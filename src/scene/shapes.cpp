#include "shadelab/shapes.h"

#include "base/parallel.h"
#include "scene/shape_finish.h"

#include <algorithm>
#include <cmath>

namespace shadelab {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Gives every triangle the winding whose face normal agrees with the exact normals at its
// corners, so that front faces, normals = "exact" and normals = "average" all agree.
void orient_to_normals(Mesh& m) {
  for (std::size_t i = 0; i < m.triangles.size(); ++i) {
    glm::uvec3& t = m.triangles[i];
    const glm::dvec3 a(m.positions[t.x]), b(m.positions[t.y]), c(m.positions[t.z]);
    const glm::uvec3 nc = m.normal_corner(i);
    const glm::dvec3 n =
        glm::dvec3(m.normals[nc.x]) + glm::dvec3(m.normals[nc.y]) + glm::dvec3(m.normals[nc.z]);
    if (glm::dot(glm::cross(b - a, c - a), n) < 0.0) {
      std::swap(t.y, t.z);
      if (!m.normal_corners.empty()) std::swap(m.normal_corners[i].y, m.normal_corners[i].z);
    }
  }
}

// Adds quad (a, b, c, d) as one polygon.
void add_quad(Mesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
  const std::uint32_t q[4] = {a, b, c, d};
  m.add_polygon(q, 4);
}

}  // namespace

Mesh finish_shape(Mesh m) {
  weld_positions(m);
  return finish_grid_shape(std::move(m));
}

Mesh finish_grid_shape(Mesh m) {
  if (!m.normals.empty()) orient_to_normals(m);
  remove_degenerate(m);
  m.degenerate = 0;  // a generator's collapsed cells are by construction, not defects to report
  return m;
}

namespace {

// A grid shape's arrays sized for its vertices (with normals) and triangles, filled by index:
// rows of the grid in parallel, no reallocation.
void size_grid(Mesh& m, std::size_t vertices, std::size_t triangles) {
  m.positions.resize(vertices);
  m.normals.resize(vertices);
  m.triangles.resize(triangles);
  m.polygons.resize(triangles);
}

// Quad (a, b, c, d) as polygon `id`, triangles t and t + 1: the fan Mesh::add_polygon cuts.
void put_quad(Mesh& m, std::size_t t, std::uint32_t id, std::uint32_t a, std::uint32_t b,
              std::uint32_t c, std::uint32_t d) {
  m.triangles[t] = {a, b, c};
  m.triangles[t + 1] = {a, c, d};
  m.polygons[t] = m.polygons[t + 1] = id;
}

// +0 for −0: one position has one bit pattern (as welding makes it for other meshes).
glm::vec3 grid_point(const glm::dvec3& p) { return glm::vec3(p + glm::dvec3(0.0)); }

}  // namespace

Mesh make_sphere(double radius, int stacks, int slices) {
  Mesh m;
  const std::size_t rings = std::size_t(stacks - 1), cols = std::size_t(slices);
  // Triangles: a fan at each pole, two a quad between rings; polygons in that order.
  size_grid(m, rings * cols + 2, 2 * rings * cols);
  const auto vertex = [&](std::size_t k, double theta, double phi) {
    const glm::dvec3 n(std::sin(theta) * std::cos(phi), std::cos(theta),
                       -std::sin(theta) * std::sin(phi));
    m.positions[k] = grid_point(radius * n);
    m.normals[k] = glm::vec3(n);
  };
  vertex(0, 0.0, 0.0);  // north pole
  const std::size_t south = rings * cols + 1;
  vertex(south, kPi, 0.0);
  const auto ring = [&](std::size_t i, std::size_t j) {
    return std::uint32_t(1 + (i - 1) * cols + (j % cols));
  };
  parallel_for(0, std::ptrdiff_t(rings), [&](std::ptrdiff_t r) {
    const std::size_t i = std::size_t(r) + 1;
    for (std::size_t j = 0; j < cols; ++j)
      vertex(ring(i, j), kPi * double(i) / stacks, 2.0 * kPi * double(j) / slices);
  });
  parallel_for(0, std::ptrdiff_t(rings) + 1, [&](std::ptrdiff_t i) {
    for (std::size_t j = 0; j < cols; ++j) {
      if (i == 0) {  // the north fan: triangles and polygons 0 … slices − 1
        m.triangles[j] = {0, ring(1, j), ring(1, j + 1)};
        m.polygons[j] = std::uint32_t(j);
      } else if (std::size_t(i) == rings) {  // the south fan, last
        const std::size_t t = cols + 2 * (rings - 1) * cols + j;
        m.triangles[t] = {std::uint32_t(south), ring(rings, j + 1), ring(rings, j)};
        m.polygons[t] = std::uint32_t(cols + (rings - 1) * cols + j);
      } else {
        const std::size_t q = (std::size_t(i) - 1) * cols + j;  // the quad's number
        put_quad(m, cols + 2 * q, std::uint32_t(cols + q), ring(i, j), ring(i + 1, j),
                 ring(i + 1, j + 1), ring(i, j + 1));
      }
    }
  });
  return finish_grid_shape(std::move(m));
}

Mesh make_torus(double major, double minor, int segments, int sides) {
  Mesh m;
  const std::size_t rows = std::size_t(segments), cols = std::size_t(sides);
  size_grid(m, rows * cols, 2 * rows * cols);
  const auto at = [&](std::size_t i, std::size_t j) {
    return std::uint32_t((i % rows) * cols + (j % cols));
  };
  parallel_for(0, std::ptrdiff_t(rows), [&](std::ptrdiff_t i) {
    for (std::size_t j = 0; j < cols; ++j) {
      const double u = 2.0 * kPi * double(i) / segments, v = 2.0 * kPi * double(j) / sides;
      const glm::dvec3 n(std::cos(v) * std::cos(u), std::sin(v), -std::cos(v) * std::sin(u));
      const glm::dvec3 centre(major * std::cos(u), 0.0, -major * std::sin(u));
      const std::uint32_t k = at(std::size_t(i), j);
      m.positions[k] = grid_point(centre + minor * n);
      m.normals[k] = glm::vec3(n);
      put_quad(m, 2 * std::size_t(k), k, k, at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
    }
  });
  return finish_grid_shape(std::move(m));
}

Mesh make_plane(double size, int subdivisions) {
  Mesh m;
  const int n = subdivisions;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      m.positions.push_back(
          grid_point({size * (double(j) / n - 0.5), 0.0, size * (double(i) / n - 0.5)}));
      m.normals.emplace_back(0.f, 1.f, 0.f);
    }
  const auto at = [&](int i, int j) { return std::uint32_t(i * (n + 1) + j); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) add_quad(m, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  return finish_grid_shape(std::move(m));
}

Mesh make_cube(double size) {
  Mesh m;
  const double h = 0.5 * size;
  for (int i = 0; i < 8; ++i)
    m.positions.emplace_back(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h);
  // Each face: its outward normal and its corners counter-clockwise seen from outside.
  struct Face {
    glm::vec3 n;
    std::uint32_t v[4];
  };
  const Face faces[6] = {{{-1, 0, 0}, {0, 4, 6, 2}}, {{1, 0, 0}, {1, 3, 7, 5}},
                         {{0, -1, 0}, {0, 1, 5, 4}}, {{0, 1, 0}, {2, 6, 7, 3}},
                         {{0, 0, -1}, {0, 2, 3, 1}}, {{0, 0, 1}, {4, 5, 7, 6}}};
  for (const Face& f : faces) {
    const std::uint32_t k = std::uint32_t(m.normals.size());
    m.normals.push_back(f.n);
    m.add_polygon(f.v, 4);
    m.normal_corners.resize(m.triangles.size(), glm::uvec3(k));
  }
  return finish_shape(std::move(m));
}

Mesh make_terrain(double size, int levels, double roughness, std::uint64_t seed) {
  const int n = 1 << levels;  // cells per side
  const int stride = n + 1;
  std::vector<double> h(std::size_t(stride) * stride, 0.0);
  // splitmix64: a generator whose output is fixed by the seed on every platform.
  std::uint64_t state = seed;
  const auto uniform = [&state] {  // in [-1, 1)
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return double(z >> 11) * (2.0 / 9007199254740992.0) - 1.0;
  };
  const auto at = [&](int i, int j) -> double& { return h[std::size_t(i) * stride + j]; };
  double amplitude = 0.25 * size * roughness;
  for (int step = n; step > 1; step /= 2, amplitude *= roughness) {
    const int half = step / 2;
    for (int i = half; i < n; i += step)  // diamond: square centres
      for (int j = half; j < n; j += step)
        at(i, j) = 0.25 * (at(i - half, j - half) + at(i - half, j + half) +
                           at(i + half, j - half) + at(i + half, j + half)) +
                   amplitude * uniform();
    for (int i = 0; i <= n; i += half)  // square: edge midpoints
      for (int j = (i / half) % 2 ? 0 : half; j <= n; j += step) {
        double sum = 0.0;
        int count = 0;
        if (i >= half) sum += at(i - half, j), ++count;
        if (i + half <= n) sum += at(i + half, j), ++count;
        if (j >= half) sum += at(i, j - half), ++count;
        if (j + half <= n) sum += at(i, j + half), ++count;
        at(i, j) = sum / count + amplitude * uniform();
      }
  }
  Mesh m;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      m.positions.push_back(
          grid_point({size * (double(j) / n - 0.5), at(i, j), size * (double(i) / n - 0.5)}));
  const auto idx = [&](int i, int j) { return std::uint32_t(i * stride + j); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      // Two triangles a cell (a terrain cell is not planar: each triangle is its own polygon).
      const std::uint32_t t0[3] = {idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)};
      const std::uint32_t t1[3] = {idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)};
      m.add_polygon(t0, 3);
      m.add_polygon(t1, 3);
    }
  return finish_grid_shape(std::move(m));
}

int CubicCurve::spans() const {
  const int n = int(points.size());
  return bezier ? (n - 1) / 3 : n - 3;
}

void CubicCurve::eval(double u, glm::dvec3& c, glm::dvec3& d1, glm::dvec3& d2, double& r,
                      double& dr) const {
  const int span = std::clamp(int(std::floor(u)), 0, spans() - 1);
  const double t = u - span, s = 1.0 - t;
  // The basis weights of the span's four points, and their first and second derivatives.
  double w[4], w1[4], w2[4];
  if (bezier) {
    w[0] = s * s * s, w[1] = 3 * s * s * t, w[2] = 3 * s * t * t, w[3] = t * t * t;
    w1[0] = -3 * s * s, w1[1] = 3 * s * s - 6 * s * t, w1[2] = 6 * s * t - 3 * t * t,
    w1[3] = 3 * t * t;
    w2[0] = 6 * s, w2[1] = 18 * t - 12, w2[2] = 6 - 18 * t, w2[3] = 6 * t;
  } else {
    w[0] = s * s * s / 6, w[1] = (3 * t * t * t - 6 * t * t + 4) / 6,
    w[2] = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6, w[3] = t * t * t / 6;
    w1[0] = -s * s / 2, w1[1] = (3 * t * t - 4 * t) / 2, w1[2] = (-3 * t * t + 2 * t + 1) / 2,
    w1[3] = t * t / 2;
    w2[0] = s, w2[1] = 3 * t - 2, w2[2] = 1 - 3 * t, w2[3] = t;
  }
  const int first = bezier ? 3 * span : span;
  glm::dvec4 p(0.0), p1(0.0), p2(0.0);
  for (int k = 0; k < 4; ++k) {
    const glm::dvec4& q = points[std::size_t(first + k)];
    p += w[k] * q, p1 += w1[k] * q, p2 += w2[k] * q;
  }
  c = glm::dvec3(p), d1 = glm::dvec3(p1), d2 = glm::dvec3(p2);
  r = p.w, dr = p1.w;
}

double CubicCurve::regular_u(double u) const {
  glm::dvec3 c, d1, d2;
  double r, dr;
  eval(u, c, d1, d2, r, dr);
  const auto regular = [&](const glm::dvec3& d) {
    return glm::length(d) > 1e-12 * (1.0 + glm::length(c));
  };
  if (regular(d1)) return u;
  // Step inside, from a millionth of a span to a tenth, until c′ is no longer zero.
  const double end = double(spans());
  for (double h = 1e-6; h <= 0.11; h *= 10) {
    const double v = u + h <= end ? u + h : u - h;
    const double w = u - h >= 0.0 ? u - h : u + h;
    for (double at : {u >= end ? w : v, u >= end ? v : w}) {
      glm::dvec3 c2, e1, e2;
      double r2, dr2;
      eval(at, c2, e1, e2, r2, dr2);
      if (regular(e1)) return at;
    }
  }
  return u;  // c′ is zero everywhere near: the curve is a point
}

CubicCurve::Point CubicCurve::at(double u) const {
  Point e;
  eval(u, e.c, e.d1, e.d2, e.r, e.dr);
  return e;
}

glm::dvec3 CubicCurve::tangent(double u) const { return tangent(at(regular_u(u))); }

glm::dvec3 CubicCurve::tangent(const Point& e) {
  return glm::length(e.d1) > 0 ? glm::normalize(e.d1) : glm::dvec3(1.0, 0.0, 0.0);
}

glm::dvec3 CubicCurve::normal(double u, const glm::dvec3& p) const {
  return normal(at(regular_u(u)), p);
}

glm::dvec3 CubicCurve::normal(const Point& e, const glm::dvec3& p) {
  const glm::dvec3 &c = e.c, &d1 = e.d1, &d2 = e.d2;
  const double r = e.r, dr = e.dr;
  const double speed = glm::length(d1);
  const glm::dvec3 T = speed > 0 ? d1 / speed : glm::dvec3(1.0, 0.0, 0.0);
  // n: the unit direction from c to p in the circle's plane (any one ⟂ T where p is on the axis).
  glm::dvec3 n = p - c;
  n -= glm::dot(n, T) * T;
  const glm::dvec3 across = std::abs(T.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  n = glm::length(n) > 0 ? glm::normalize(n) : glm::normalize(glm::cross(T, across));
  if (!(speed > 0)) return n;  // a curve that is one point: a sphere's normal
  // κ = (c″ − (c″·T)T) / |c′|²: the curvature vector, towards the centre of curvature.
  const glm::dvec3 kappa = (d2 - glm::dot(d2, T) * T) / (speed * speed);
  const glm::dvec3 m = speed * (1.0 - r * glm::dot(n, kappa)) * n - dr * T;
  // Zero where a tube wider than its curvature folds over (r·n·κ = 1, r′ = 0): the surface has
  // no normal there; the radial direction is the limit from the tube's outer side.
  return glm::length(m) > 0 ? glm::normalize(m) : n;
}

CubicCurve CubicCurve::as_bezier() const {
  if (bezier) return *this;
  CubicCurve out;
  out.bezier = true;
  for (int span = 0; span < spans(); ++span) {
    const glm::dvec4 &a = points[std::size_t(span)], &b = points[std::size_t(span + 1)],
                     &c = points[std::size_t(span + 2)], &d = points[std::size_t(span + 3)];
    if (span == 0) out.points.push_back((a + 4.0 * b + c) / 6.0);
    out.points.push_back((2.0 * b + c) / 3.0);
    out.points.push_back((b + 2.0 * c) / 3.0);
    out.points.push_back((b + 4.0 * c + d) / 6.0);
  }
  return out;
}

Mesh make_curve(const CubicCurve& curve, int segments, int sides, std::vector<double>* ring_u) {
  const int rings = curve.spans() * segments + 1;
  Mesh m;
  size_grid(m, std::size_t(rings) * sides, 2 * std::size_t(rings - 1) * sides);
  if (ring_u) ring_u->assign(m.positions.size(), 0.0);
  // The frame: N at the first ring ⟂ T (from the axis least along T), carried to each next
  // ring by Wang et al.'s double reflection, which keeps it rotation-minimising.
  glm::dvec3 N(0.0);
  glm::dvec3 last_c(0.0), last_T(0.0);
  for (int i = 0; i < rings; ++i) {
    const double u = double(i) / segments;
    const CubicCurve::Point ring = curve.at(u);  // the circle's centre and radius
    const glm::dvec3& c = ring.c;
    const double r = ring.r;
    // The tangent and the normals, from the point they take (regular_u): evaluated once a ring.
    const CubicCurve::Point regular = curve.at(curve.regular_u(u));
    const glm::dvec3 T = CubicCurve::tangent(regular);
    if (i == 0) {
      const glm::dvec3 a = std::abs(T.x) < 0.6 ? glm::dvec3(1, 0, 0)
                           : std::abs(T.y) < 0.6 ? glm::dvec3(0, 1, 0)
                                                 : glm::dvec3(0, 0, 1);
      N = glm::normalize(a - glm::dot(a, T) * T);
    } else {
      const glm::dvec3 v1 = c - last_c;
      const double c1 = glm::dot(v1, v1);
      glm::dvec3 rl = N, tl = last_T;
      if (c1 > 0) rl -= (2.0 / c1) * glm::dot(v1, N) * v1, tl -= (2.0 / c1) * glm::dot(v1, last_T) * v1;
      const glm::dvec3 v2 = T - tl;
      const double c2 = glm::dot(v2, v2);
      N = c2 > 0 ? rl - (2.0 / c2) * glm::dot(v2, rl) * v2 : rl;
      N = glm::normalize(N - glm::dot(N, T) * T);
    }
    const glm::dvec3 B = glm::cross(T, N);
    for (int j = 0; j < sides; ++j) {
      const double phi = 2.0 * kPi * j / sides;
      const glm::dvec3 n = std::cos(phi) * N + std::sin(phi) * B;
      const std::size_t k = std::size_t(i) * sides + j;
      m.positions[k] = grid_point(c + r * n);
      m.normals[k] = glm::vec3(CubicCurve::normal(regular, c + n));
      if (ring_u) (*ring_u)[k] = u;
    }
    last_c = c, last_T = T;
  }
  for (int i = 0; i + 1 < rings; ++i)
    for (int j = 0; j < sides; ++j) {
      const auto at = [&](int a, int b) { return std::uint32_t(a * sides + (b % sides)); };
      const std::uint32_t id = std::uint32_t(i * sides + j);
      put_quad(m, 2 * std::size_t(id), id, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
    }
  return finish_grid_shape(std::move(m));
}

Mesh tessellate(const AnalyticShape& s) {
  using Kind = AnalyticShape::Kind;
  switch (s.kind) {
    case Kind::Sphere:
      return make_sphere(s.radius, s.stacks, s.slices);
    case Kind::Torus:
      return make_torus(s.major, s.minor, s.segments, s.sides);
    case Kind::Plane:
      return make_plane(s.size, s.subdivisions);
    case Kind::Cube:
      return make_cube(s.size);
    case Kind::Teapot:
      return make_teapot(s.tessellation);
    case Kind::Curve:
      return make_curve(s.curve, s.segments, s.sides);
    case Kind::None:
      break;
  }
  return {};
}

double shape_triangles(const AnalyticShape& s) {
  using Kind = AnalyticShape::Kind;
  switch (s.kind) {
    case Kind::Sphere:
      return 2.0 * s.slices * (s.stacks - 1);
    case Kind::Torus:
      return 2.0 * s.segments * s.sides;
    case Kind::Plane:
      return 2.0 * s.subdivisions * s.subdivisions;
    case Kind::Cube:
      return 12.0;
    case Kind::Teapot:
      return 2.0 * 32 * s.tessellation * s.tessellation;
    case Kind::Curve:
      return 2.0 * s.curve.spans() * s.segments * s.sides;
    case Kind::None:
      break;
  }
  return 0.0;
}

bool set_resolution(AnalyticShape& s, int t) {
  using Kind = AnalyticShape::Kind;
  switch (s.kind) {
    case Kind::Sphere:
      s.stacks = t, s.slices = 2 * t;
      return true;
    case Kind::Torus:
      s.sides = t, s.segments = 2 * t;
      return true;
    case Kind::Teapot:
      s.tessellation = t;
      return true;
    case Kind::Curve:  // as the torus: t around, 2t along each span
      s.sides = t, s.segments = 2 * t;
      return true;
    case Kind::Plane:  // exact at any size, but its Gouraud and flat shading are not
      s.subdivisions = t;
      return true;
    case Kind::Cube:
    case Kind::None:
      break;
  }
  return false;
}

}  // namespace shadelab
