#include "shadelab/normals.h"

#include <algorithm>
#include <cmath>

#include "base/parallel.h"

namespace shadelab {

namespace {

// A weighted sum shorter than this fraction of the sum of its weights has cancelled: its
// direction means nothing and the face normal stands in.
constexpr double kCancelled = 1e-6;

struct Face {
  glm::dvec3 n;  // unit normal
  double area;
  double angle[3];  // interior angle at each corner
};

struct FaceNormal {
  glm::dvec3 n;  // unit
  double area;
};

FaceNormal face_normal_of(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::dvec3 A(a), B(b), C(c);
  const glm::dvec3 cr = glm::cross(B - A, C - A);
  const double len = glm::length(cr);
  return {len > 0.0 ? cr / len : glm::dvec3(0.0), 0.5 * len};
}

Face face_of(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::dvec3 A(a), B(b), C(c);
  const FaceNormal fn = face_normal_of(a, b, c);
  Face f;
  f.n = fn.n;
  f.area = fn.area;
  const auto angle = [](const glm::dvec3& p, const glm::dvec3& q, const glm::dvec3& r) {
    const glm::dvec3 u = q - p, v = r - p;
    return std::atan2(glm::length(glm::cross(u, v)), glm::dot(u, v));
  };
  f.angle[0] = angle(A, B, C);
  f.angle[1] = angle(B, C, A);
  f.angle[2] = angle(C, A, B);
  return f;
}

// Polygon `t`'s index: a triangle of a polygon fanned into several shares its polygon's.
struct Polygons {
  const std::vector<std::uint32_t>& of;
  std::uint32_t operator()(std::size_t t) const { return of.empty() ? std::uint32_t(t) : of[t]; }
};

// Each vertex's sum made unit, out.normals[v]; a vertex whose sum cancels gets each face's own
// normal at its corners instead.
void normalise_sums(const std::vector<glm::vec3>& positions,
                    const std::vector<glm::uvec3>& triangles, const std::vector<glm::dvec3>& sum,
                    const std::vector<double>& total, CornerNormals& out, int threads) {
  const std::size_t nt = triangles.size(), nv = positions.size();
  out.normals.resize(nv);
  std::vector<std::uint8_t> cancelled(nv, 0);
  const bool any_cancelled = parallel_count(threads, std::ptrdiff_t(nv), [&](std::ptrdiff_t v) {
    const double len = glm::length(sum[v]);
    if (len > kCancelled * total[v]) {
      out.normals[v] = glm::vec3(sum[v] / len);
      return false;
    }
    cancelled[v] = 1;
    return true;
  }) > 0;
  if (!any_cancelled) {
    std::copy(triangles.begin(), triangles.end(), out.corners.begin());
    return;
  }
  for (std::size_t t = 0; t < nt; ++t) {
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t v = triangles[t][j];
      if (cancelled[v]) {
        out.corners[t][j] = std::uint32_t(out.normals.size());
        const glm::uvec3 tri = triangles[t];
        out.normals.push_back(
            glm::vec3(face_normal_of(positions[tri.x], positions[tri.y], positions[tri.z]).n));
      } else {
        out.corners[t][j] = v;
      }
    }
  }
}

// One normal a vertex (no crease): out.normals[v] for each vertex, out.corners = triangles; a
// vertex whose sum cancels gets each face's own normal at its corners instead.
void plain_normals(const std::vector<glm::vec3>& positions,
                   const std::vector<glm::uvec3>& triangles, Polygons polygon,
                   NormalSource weighting, CornerNormals& out, int threads) {
  const std::size_t nt = triangles.size(), nv = positions.size();
  // One normal a vertex: Σ w_k N_k scattered from the faces to their corners in triangle
  // order — the order, and so the rounding, of a sum over each vertex's faces. Each thread
  // owns a range of vertices and takes the faces that touch it, computing only the weight the
  // rule needs (the angles' atan2 were most of a 4M-triangle sphere's normals), and no face
  // normals are stored. For the notes' plain average a polygon counts once: its triangles at
  // a vertex are consecutive, so a vertex remembers the last polygon it took.
  std::vector<glm::dvec3> sum(nv, glm::dvec3(0.0));
  std::vector<double> total(nv, 0.0);
  std::vector<std::uint32_t> last_polygon(weighting == NormalSource::Average ? nv : 0,
                                          std::uint32_t(-1));
  // Each thread sums the vertices of its own range, in triangle order: the same sums whatever
  // the threads.
  parallel_team(threads, [&](int me_, int team) {
    const std::size_t threads = std::size_t(team), me = std::size_t(me_);
    const std::uint32_t lo = std::uint32_t(nv * me / threads);
    const std::uint32_t hi = std::uint32_t(nv * (me + 1) / threads);
    for (std::size_t t = 0; t < nt; ++t) {
      const glm::uvec3 tri = triangles[t];
      const bool mine[3] = {tri.x >= lo && tri.x < hi, tri.y >= lo && tri.y < hi,
                            tri.z >= lo && tri.z < hi};
      if (!(mine[0] || mine[1] || mine[2])) continue;
      glm::dvec3 n;
      double w[3] = {1.0, 1.0, 1.0};
      if (weighting == NormalSource::Angle) {
        const Face f = face_of(positions[tri.x], positions[tri.y], positions[tri.z]);
        n = f.n;
        for (int j = 0; j < 3; ++j) w[j] = f.angle[j];
      } else {
        const FaceNormal f = face_normal_of(positions[tri.x], positions[tri.y], positions[tri.z]);
        n = f.n;
        if (weighting == NormalSource::Area) w[0] = w[1] = w[2] = f.area;
      }
      const std::uint32_t poly = polygon(t);
      for (int j = 0; j < 3; ++j) {
        if (!mine[j]) continue;
        const std::uint32_t v = tri[j];
        if (weighting == NormalSource::Average) {
          if (last_polygon[v] == poly) continue;
          last_polygon[v] = poly;
        }
        sum[v] += w[j] * n;
        total[v] += w[j];
      }
    }
  });
  normalise_sums(positions, triangles, sum, total, out, threads);
}

// Creased: a normal per corner, the sum over the faces at its vertex that bend from its own
// face by at most the crease; the corners at one vertex that come out equal share it.
void creased_normals(const std::vector<glm::vec3>& positions,
                     const std::vector<glm::uvec3>& triangles, Polygons polygon,
                     NormalSource weighting, double crease_deg, CornerNormals& out,
                     int threads) {
  const std::size_t nt = triangles.size(), nv = positions.size();
  std::vector<Face> faces(nt);
  parallel_for(threads, std::ptrdiff_t(nt), [&](std::ptrdiff_t t) {
    const glm::uvec3 tri = triangles[t];
    faces[t] = face_of(positions[tri.x], positions[tri.y], positions[tri.z]);
  });

  // Incident corners of each vertex (t·3 + j), in triangle order, as a compressed list.
  std::vector<std::uint32_t> first(nv + 1, 0), incident(3 * nt);
  for (const glm::uvec3& tri : triangles)
    for (int j = 0; j < 3; ++j) ++first[tri[j] + 1];
  for (std::size_t v = 0; v < nv; ++v) first[v + 1] += first[v];
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t t = 0; t < nt; ++t)
      for (int j = 0; j < 3; ++j) incident[fill[triangles[t][j]]++] = std::uint32_t(3 * t + j);
  }

  const auto weight = [&](std::uint32_t corner) {
    const std::uint32_t t = corner / 3;
    switch (weighting) {
      case NormalSource::Area:
        return faces[t].area;
      case NormalSource::Angle:
        return faces[t].angle[corner % 3];
      default:
        return 1.0;
    }
  };
  // Σ w_k N_k over the corners at v whose face bends from `reference` by at most the crease.
  // For the notes' plain average a polygon counts once: its triangles at v are consecutive.
  const double cos_crease = std::cos(crease_deg * 3.14159265358979323846 / 180.0);
  const auto sum_at = [&](std::size_t v, const glm::dvec3& reference, double& total) {
    glm::dvec3 sum(0.0);
    total = 0.0;
    std::uint32_t last_polygon = std::uint32_t(-1);
    for (std::uint32_t k = first[v]; k < first[v + 1]; ++k) {
      const std::uint32_t corner = incident[k], t = corner / 3;
      if (glm::dot(faces[t].n, reference) < cos_crease) continue;
      if (weighting == NormalSource::Average) {
        if (polygon(t) == last_polygon) continue;
        last_polygon = polygon(t);
      }
      const double w = weight(corner);
      sum += w * faces[t].n;
      total += w;
    }
    return sum;
  };

  out.normals.reserve(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const std::size_t first_here = out.normals.size();
    for (std::uint32_t k = first[v]; k < first[v + 1]; ++k) {
      const std::uint32_t corner = incident[k], t = corner / 3;
      double total;
      const glm::dvec3 sum = sum_at(v, faces[t].n, total);
      const double len = glm::length(sum);
      const glm::vec3 n = len > kCancelled * total ? glm::vec3(sum / len) : glm::vec3(faces[t].n);
      std::size_t id = first_here;
      while (id < out.normals.size() && out.normals[id] != n) ++id;
      if (id == out.normals.size()) out.normals.push_back(n);
      out.corners[t][corner % 3] = std::uint32_t(id);
    }
  }
}

}  // namespace

CornerNormals smooth_normals(const std::vector<glm::vec3>& positions,
                             const std::vector<glm::uvec3>& triangles,
                             const std::vector<std::uint32_t>& polygons, NormalSource weighting,
                             double crease_deg, int threads) {
  CornerNormals out;
  out.corners.resize(triangles.size());
  if (crease_deg < 180.0)
    creased_normals(positions, triangles, Polygons{polygons}, weighting, crease_deg, out,
                    threads);
  else
    plain_normals(positions, triangles, Polygons{polygons}, weighting, out, threads);
  return out;
}

CornerNormals given_normals(const std::vector<glm::vec3>& positions,
                            const std::vector<glm::uvec3>& triangles,
                            std::vector<glm::vec3> normals,
                            const std::vector<glm::uvec3>& corners) {
  CornerNormals out;
  std::vector<std::uint8_t> zero(normals.size(), 0);
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const glm::dvec3 n(normals[i]);
    const double len = glm::length(n);
    if (len > 0.0 && std::isfinite(len))
      normals[i] = glm::vec3(n / len);
    else
      zero[i] = 1;
  }
  out.normals = std::move(normals);
  out.corners = corners;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    glm::uvec3& c = out.corners[t];
    if (!(zero[c.x] || zero[c.y] || zero[c.z])) continue;
    const glm::uvec3 tri = triangles[t];
    const glm::vec3 fn(face_normal_of(positions[tri.x], positions[tri.y], positions[tri.z]).n);
    for (int j = 0; j < 3; ++j)
      if (zero[c[j]]) {
        c[j] = std::uint32_t(out.normals.size());
        out.normals.push_back(fn);
      }
  }
  return out;
}

}  // namespace shadelab
