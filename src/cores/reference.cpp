#include "cores/reference.h"
#include "shading/shading.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "cores/embree_device.h"
#include "shadelab/error.h"
#include "shadelab/shapes.h"
#include "shadelab/transform.h"

namespace shadelab {

namespace {

using Kind = AnalyticShape::Kind;

// Newton stops when a step moves t (or u, v) by less than this, relative; it gives up after
// kMaxNewton steps and keeps the tessellated hit (never seen on the test scenes).
constexpr double kNewtonTolerance = 1e-13;
constexpr int kMaxNewton = 20;

struct RefObject {
  AnalyticShape shape;
  glm::dmat4 to_object;  // camera-relative → object space
  glm::dmat3 normals;    // object-space normals → camera-relative
  std::uint32_t material;
  // Teapot: for each fine triangle, the (u, v) of its corners and its patch.
  std::vector<glm::vec2> corner_uv;
  std::vector<std::uint16_t> patch_of;
  // Curve: for each fine triangle, the curve parameter u at its corners.
  std::vector<double> corner_u;
};

// Shapes found on a fine tessellation first, then polished onto their true surface.
bool polished(AnalyticShape::Kind k) {
  return k == AnalyticShape::Kind::Torus || k == AnalyticShape::Kind::Teapot ||
         k == AnalyticShape::Kind::Curve;
}

// Smallest root of a·t² + 2b·t + c = 0 above t_min, in the cancellation-free form.
bool smallest_root(double a, double b, double c, double t_min, double& t) {
  const double disc = b * b - a * c;
  if (disc < 0 || a == 0) return false;
  const double q = -(b + std::copysign(std::sqrt(disc), b));
  double t0 = q / a, t1 = q != 0 ? c / q : t0;
  if (t0 > t1) std::swap(t0, t1);
  t = t0 >= t_min ? t0 : t1;
  return t >= t_min;
}

}  // namespace

struct ReferenceCore::Impl {
  const PreparedScene& ps;
  std::vector<RefObject> objects;
  EmbreeDevice device;
  RTCScene scene = nullptr;
  std::vector<int> geom_object;  // Embree geometry → object

  Impl(const PreparedScene& p, int threads) : ps(p), device(threads) {}

  // Closed forms, in object space: t along o + t·d, and the object-space normal.
  bool intersect_closed(const RefObject& ob, const glm::dvec3& o, const glm::dvec3& d, double t_min,
                        double& t, glm::dvec3& n) const {
    const AnalyticShape& s = ob.shape;
    if (s.kind == Kind::Sphere) {
      if (!smallest_root(glm::dot(d, d), glm::dot(o, d), glm::dot(o, o) - s.radius * s.radius,
                         t_min, t))
        return false;
      n = (o + t * d) / s.radius;
      return true;
    }
    if (s.kind == Kind::Plane) {
      if (d.y == 0) return false;
      t = -o.y / d.y;
      const glm::dvec3 p = o + t * d;
      if (!(t >= t_min) || std::abs(p.x) > 0.5 * s.size || std::abs(p.z) > 0.5 * s.size)
        return false;
      n = {0, 1, 0};
      return true;
    }
    // Cube: slabs
    const double h = 0.5 * s.size;
    double t_enter = -HUGE_VAL, t_exit = HUGE_VAL;
    int axis_enter = 0, axis_exit = 0;
    for (int a = 0; a < 3; ++a) {
      if (d[a] == 0) {
        if (std::abs(o[a]) > h) return false;
        continue;
      }
      double t0 = (-h - o[a]) / d[a], t1 = (h - o[a]) / d[a];
      if (t0 > t1) std::swap(t0, t1);
      if (t0 > t_enter) t_enter = t0, axis_enter = a;
      if (t1 < t_exit) t_exit = t1, axis_exit = a;
    }
    if (t_enter > t_exit) return false;
    const int axis = t_enter >= t_min ? axis_enter : axis_exit;
    t = t_enter >= t_min ? t_enter : t_exit;
    if (!(t >= t_min)) return false;
    n = glm::dvec3(0.0);
    n[axis] = (o + t * d)[axis] > 0 ? 1.0 : -1.0;
    return true;
  }

  // The torus (y axis, major R, minor r): f(p) = (|p|² + R² − r²)² − 4R²(x² + z²) = 0,
  // Newton along the ray from the tessellated hit.
  int polish_torus(const AnalyticShape& s, const glm::dvec3& o, const glm::dvec3& d, double& t,
                   glm::dvec3& n, double& residual) const {
    const double R2 = s.major * s.major, k = R2 - s.minor * s.minor;
    int it = 0;
    const auto grad = [&](const glm::dvec3& p) {
      const double q = glm::dot(p, p) + k;
      return 4.0 * q * p - 8.0 * R2 * glm::dvec3(p.x, 0.0, p.z);
    };
    for (; it < kMaxNewton; ++it) {
      const glm::dvec3 p = o + t * d;
      const double q = glm::dot(p, p) + k;
      const double f = q * q - 4.0 * R2 * (p.x * p.x + p.z * p.z);
      const double df = glm::dot(grad(p), d);
      if (df == 0) break;
      const double step = f / df;
      t -= step;
      if (std::abs(step) <= kNewtonTolerance * std::abs(t)) break;
    }
    const glm::dvec3 p = o + t * d, g = grad(p);
    const double q = glm::dot(p, p) + k;
    residual = std::abs(q * q - 4.0 * R2 * (p.x * p.x + p.z * p.z)) / glm::length(g);
    n = glm::normalize(g);
    return it + 1;
  }

  // A curve's tube: p = o + t·d on the circle at u — (p − c)·c′ = 0 and |p − c|² = r² — by
  // Newton in (u, t). Returns the iterations; `residual` is p's distance to that circle.
  int polish_curve(const CubicCurve& curve, const glm::dvec3& o, const glm::dvec3& d, double& u,
                   double& t, double& residual) const {
    int it = 0;
    glm::dvec3 c, d1, d2;
    double r, dr;
    for (; it < kMaxNewton; ++it) {
      curve.eval(u, c, d1, d2, r, dr);
      const glm::dvec3 q = o + t * d - c;
      const double f1 = glm::dot(q, d1), f2 = glm::dot(q, q) - r * r;
      const double a = -glm::dot(d1, d1) + glm::dot(q, d2), b = glm::dot(d, d1);
      const double e = -2.0 * glm::dot(q, d1) - 2.0 * r * dr, g = 2.0 * glm::dot(q, d);
      const double det = a * g - b * e;
      if (det == 0) break;
      const double du = (f1 * g - b * f2) / det, dt = (a * f2 - e * f1) / det;
      u = std::clamp(u - du, 0.0, double(curve.spans()));
      t -= dt;
      if (std::abs(dt) <= kNewtonTolerance * std::abs(t) && std::abs(du) < 1e-12) break;
    }
    curve.eval(u, c, d1, d2, r, dr);
    const glm::dvec3 q = o + t * d - c, T = curve.tangent(u);
    const double along = glm::dot(q, T);
    residual = std::hypot(along, glm::length(q - along * T) - r);
    return it + 1;
  }

  // A patch: S(u, v) = o + t·d, Newton in (u, v, t) with the Jacobian [Su, Sv, −d].
  int polish_patch(const BezierPatch& patch, const glm::dvec3& o, const glm::dvec3& d, double& u,
                   double& v, double& t) const {
    int it = 0;
    for (; it < kMaxNewton; ++it) {
      const glm::dvec3 S = patch.eval(u, v);
      glm::dvec3 su, sv;
      patch.derivatives(u, v, su, sv);
      const glm::dvec3 F = S - (o + t * d);
      const glm::dmat3 J(su, sv, -d);
      const double det = glm::determinant(J);
      if (det == 0) break;
      const glm::dvec3 step = glm::inverse(J) * F;
      u = std::clamp(u - step.x, 0.0, 1.0);
      v = std::clamp(v - step.y, 0.0, 1.0);
      t -= step.z;
      if (std::abs(step.z) <= kNewtonTolerance * std::abs(t) && std::abs(step.x) < 1e-12 &&
          std::abs(step.y) < 1e-12)
        break;
    }
    return it + 1;
  }
};

namespace {

std::uint64_t fine_triangles(const AnalyticShape& s) {
  using C = ReferenceCore;
  switch (s.kind) {
    case Kind::Torus:
      return 2 * std::uint64_t(C::kTorusSegments) * C::kTorusSides;
    case Kind::Teapot:
      return 2 * std::uint64_t(teapot_patches().size()) * C::kTeapotTessellation *
             C::kTeapotTessellation;
    case Kind::Curve:
      return 2 * std::uint64_t(s.curve.spans()) * C::kCurveSegments * C::kCurveSides;
    default:
      return 0;
  }
}

}  // namespace

std::uint64_t reference_triangles(const Scene& scene) {
  std::uint64_t n = 0;
  for (const Object& o : scene.objects) n += fine_triangles(o.shape);
  return n;
}

void check_reference_scene(const Scene& scene) {
  std::uint64_t total = 0;
  for (const Object& o : scene.objects) {
    const std::string where = o.where.empty() ? scene.name : o.where;
    if (o.shape.kind == Kind::None)
      throw InputError(
          fmt::format("{}: {}: the reference core renders only shapes with a true surface "
                      "(sphere, torus, plane, cube, teapot, curve), not meshes or terrain",
                      where, o.label));
    total += fine_triangles(o.shape);
    if (total > kMaxReferenceTriangles)
      throw InputError(fmt::format(
          "{}: {}: the reference core's fine tessellation{} comes to {:.3g} triangles, more "
          "than the {:.3g} it builds{}",
          where, o.label, o.shape.kind == Kind::Curve
                              ? fmt::format(" ({} spans of {} triangles)", o.shape.curve.spans(),
                                            fine_triangles(o.shape) / o.shape.curve.spans())
                              : "",
          double(total), double(kMaxReferenceTriangles),
          o.shape.kind == Kind::Curve ? ": give the curve fewer control points" : ""));
  }
}

ReferenceCore::ReferenceCore(const Scene& scene, const PreparedScene& ps, int threads)
    : impl_(std::make_unique<Impl>(ps, threads)) {
  Impl& m = *impl_;
  const std::uint32_t default_material = std::uint32_t(scene.materials.size());
  check_reference_scene(scene);
  m.scene = new_robust_scene(m.device, RTC_BUILD_QUALITY_MEDIUM);
  const glm::dmat4 eye = translation(-scene.camera.eye);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    RefObject ob;
    ob.shape = o.shape;
    const glm::dmat4 to_camera = eye * object_to_world(o.transform);
    ob.to_object = glm::inverse(to_camera);
    ob.normals = normal_matrix(to_camera);
    ob.material = o.material >= 0 ? std::uint32_t(o.material) : default_material;
    if (polished(o.shape.kind)) {
      // The fine tessellation the hit is first found on, camera-relative.
      std::vector<glm::vec3> positions;
      std::vector<glm::uvec3> triangles;
      if (o.shape.kind == Kind::Curve) {
        std::vector<double> vertex_u;
        const Mesh fine = make_curve(o.shape.curve, kCurveSegments, kCurveSides, &vertex_u);
        for (const glm::vec3& p : fine.positions)
          positions.emplace_back(to_camera * glm::dvec4(glm::dvec3(p), 1.0));
        triangles = fine.triangles;
        for (const glm::uvec3& t : triangles)
          for (int j = 0; j < 3; ++j) ob.corner_u.push_back(vertex_u[t[j]]);
      } else if (o.shape.kind == Kind::Torus) {
        const Mesh fine = make_torus(o.shape.major, o.shape.minor, kTorusSegments, kTorusSides);
        for (const glm::vec3& p : fine.positions)
          positions.emplace_back(to_camera * glm::dvec4(glm::dvec3(p), 1.0));
        triangles = fine.triangles;
      } else {
        const int n = kTeapotTessellation;
        const auto& patches = teapot_patches();
        for (std::size_t pi = 0; pi < patches.size(); ++pi) {
          const std::uint32_t base = std::uint32_t(positions.size());
          for (int a = 0; a <= n; ++a)
            for (int b = 0; b <= n; ++b)
              positions.emplace_back(
                  to_camera * glm::dvec4(patches[pi].eval(double(a) / n, double(b) / n), 1.0));
          const auto at = [&](int a, int b) { return base + std::uint32_t(a * (n + 1) + b); };
          const auto uv = [&](int a, int b) { return glm::vec2(float(a) / n, float(b) / n); };
          for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b) {
              triangles.push_back({at(a, b), at(a + 1, b), at(a + 1, b + 1)});
              ob.corner_uv.insert(ob.corner_uv.end(), {uv(a, b), uv(a + 1, b), uv(a + 1, b + 1)});
              triangles.push_back({at(a, b), at(a + 1, b + 1), at(a, b + 1)});
              ob.corner_uv.insert(ob.corner_uv.end(), {uv(a, b), uv(a + 1, b + 1), uv(a, b + 1)});
              ob.patch_of.insert(ob.patch_of.end(), {std::uint16_t(pi), std::uint16_t(pi)});
            }
        }
      }
      // A tube of zero radius has no triangles, and nothing to hit.
      const unsigned id = attach_triangles(m.device, m.scene, positions.data(), positions.size(),
                                           triangles.data(), triangles.size());
      if (id != RTC_INVALID_GEOMETRY_ID) {
        if (m.geom_object.size() <= id) m.geom_object.resize(id + 1, -1);
        m.geom_object[id] = int(i);
      }
    }
    m.objects.push_back(std::move(ob));
  }
  rtcCommitScene(m.scene);
  m.device.throw_if_error();
}

ReferenceCore::~ReferenceCore() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
}

bool ReferenceCore::intersect(const glm::dvec3& d, ReferenceHit& hit) const {
  return intersect(glm::dvec3(0.0), d, impl_->ps.camera.near, HUGE_VAL, hit);
}

bool ReferenceCore::intersect(const glm::dvec3& origin, const glm::dvec3& d, double near,
                              double t_max, ReferenceHit& hit) const {
  const Impl& m = *impl_;
  double best = t_max;
  glm::dvec3 best_n(0.0);
  int best_object = -1, iterations = 0;
  double best_residual = 0;
  for (std::size_t i = 0; i < m.objects.size(); ++i) {
    const RefObject& ob = m.objects[i];
    if (polished(ob.shape.kind)) continue;
    const glm::dvec3 o = glm::dvec3(ob.to_object * glm::dvec4(origin, 1)),
                     od = glm::dmat3(ob.to_object) * d;
    double t;
    glm::dvec3 n;
    if (m.intersect_closed(ob, o, od, near, t, n) && t < best)
      best = t, best_n = ob.normals * n, best_object = int(i), best_residual = 0;
  }
  if (!m.geom_object.empty()) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    rh.ray.org_x = float(origin.x), rh.ray.org_y = float(origin.y), rh.ray.org_z = float(origin.z);
    rh.ray.dir_x = float(d.x), rh.ray.dir_y = float(d.y), rh.ray.dir_z = float(d.z);
    rh.ray.tnear = float(near);
    rh.ray.tfar = std::isfinite(best) ? float(best) : std::numeric_limits<float>::infinity();
    rh.ray.mask = ~0u, rh.ray.flags = 0, rh.ray.time = 0, rh.ray.id = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(m.scene, &context, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      const int i = m.geom_object[rh.hit.geomID];
      const RefObject& ob = m.objects[i];
      const glm::dvec3 o = glm::dvec3(ob.to_object * glm::dvec4(origin, 1)),
                       od = glm::dmat3(ob.to_object) * d;
      double t = rh.ray.tfar, residual = 0;
      glm::dvec3 n;
      if (ob.shape.kind == Kind::Torus) {
        iterations = m.polish_torus(ob.shape, o, od, t, n, residual);
      } else if (ob.shape.kind == Kind::Curve) {
        const std::size_t p = rh.hit.primID;
        const double b1 = rh.hit.u, b2 = rh.hit.v;
        double u = (1.0 - b1 - b2) * ob.corner_u[3 * p] + b1 * ob.corner_u[3 * p + 1] +
                   b2 * ob.corner_u[3 * p + 2];
        iterations = m.polish_curve(ob.shape.curve, o, od, u, t, residual);
        n = ob.shape.curve.normal(u, o + t * od);
      } else {
        const std::size_t p = rh.hit.primID;
        const float b1 = rh.hit.u, b2 = rh.hit.v;
        const glm::vec2 uv = (1.f - b1 - b2) * ob.corner_uv[3 * p] + b1 * ob.corner_uv[3 * p + 1] +
                             b2 * ob.corner_uv[3 * p + 2];
        double u = uv.x, v = uv.y;
        const BezierPatch& patch = teapot_patches()[ob.patch_of[p]];
        iterations = m.polish_patch(patch, o, od, u, v, t);
        n = patch.normal(u, v);
        residual = glm::length(patch.eval(u, v) - (o + t * od));
      }
      if (t >= near && t < best)
        best = t, best_n = ob.normals * n, best_object = i, best_residual = residual;
    }
  }
  if (best_object < 0) return false;
  hit.t = best;
  hit.position = origin + best * d;
  hit.normal = glm::normalize(best_n);
  if (m.ps.lighting.two_sided && glm::dot(hit.normal, d) > 0)
    hit.normal = -hit.normal;  // seen from behind
  hit.object = best_object;
  hit.newton_iterations = iterations;
  hit.residual = best_residual;
  return true;
}

// Exact occlusion: a ray from each hit's point towards each shadowing light, against the true
// surfaces. The point was rounded to float (hits.point): it is moved off the surface along its
// exact normal, to the light's side, by ShadowLanes::kShadowOffset of its size, as the
// triangle cores move theirs.
void ReferenceCore::shadow_tile(const Tile& tile, TileHits& hits) const {
  const PreparedScene& ps = impl_->ps;
  const std::size_t n = tile.pixels() * std::size_t(ps.spp);
  for (std::size_t i = 0; i < n; ++i) {
    if (hits.prim[i] == kMiss) continue;
    const glm::dvec3 P(hits.point[i]), N(hits.normal[i]);
    const double scale = std::max({std::abs(P.x), std::abs(P.y), std::abs(P.z), 1e-30});
    for (const Light& light : ps.lighting.lights) {
      if (!light.shadows) continue;
      const glm::dvec3 towards =
          light.directional ? glm::dvec3(light.to_light) : glm::dvec3(light.position) - P;
      // Facing away, the light adds nothing: no ray (lit), as the triangle cores decide it.
      if (glm::dot(N, towards) <= 0) {
        hits.visibility(light.shadow_index)[i] = 1.f;
        continue;
      }
      const double offset = double(ShadowLanes::kShadowOffset) * scale;
      const glm::dvec3 o = P + (glm::dot(N, towards) >= 0 ? offset : -offset) * N;
      const glm::dvec3 d = light.directional ? towards : glm::dvec3(light.position) - o;
      ReferenceHit h;
      const bool blocked = intersect(o, d, 0.0, light.directional ? HUGE_VAL : 1.0, h);
      hits.visibility(light.shadow_index)[i] = blocked ? 0.f : 1.f;
    }
  }
}

void ReferenceCore::trace_tile(const Tile& tile, TileHits& hits) const {
  const PreparedScene& ps = impl_->ps;
  const CameraFrame& c = ps.camera;
  const int spp = ps.spp, k = samples_per_side(spp);
  const glm::dvec3 fwd(c.forward), right(c.right), up(c.up);
  const double tx = double(c.tan_half_fov) * c.aspect, ty = c.tan_half_fov;
  for (int s = 0; s < spp; ++s)
    for (int y = tile.y0; y < tile.y1; ++y)
      for (int x = tile.x0; x < tile.x1; ++x) {
        const std::size_t i = tile_sample_index(tile, x, y, s);
        // The sample's direction in double, as CameraFrame::ray_direction places it.
        const double px = x + sample_offset(s % k, k), py = y + sample_offset(s / k, k);
        const double nx = 2.0 * px / c.width - 1.0, ny = 1.0 - 2.0 * py / c.height;
        const glm::dvec3 d = fwd + right * (nx * tx) + up * (ny * ty);
        ReferenceHit h;
        if (!intersect(d, h)) {
          hits.prim[i] = kMiss;
          hits.depth[i] = std::numeric_limits<float>::infinity();
          continue;
        }
        hits.prim[i] = std::uint32_t(h.object);
        hits.b1[i] = hits.b2[i] = 0.f;
        hits.depth[i] = float(h.t);
        hits.point[i] = glm::vec3(h.position);
        hits.normal[i] = glm::vec3(h.normal);
        hits.material[i] = impl_->objects[std::size_t(h.object)].material;
      }
}

}  // namespace shadelab
