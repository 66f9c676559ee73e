// The oracle renderer (oracle.h). Nothing here calls into src/: only the Scene's types are used.
#include "oracle.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace shadelab::oracle {

namespace {

using glm::dvec2;
using glm::dvec3;

constexpr double kPi = 3.14159265358979323846;

// A triangle in world space, with everything its shading needs.
struct Tri {
  dvec3 p[3];
  dvec3 n[3];   // unit vertex normals (Gouraud, Phong)
  dvec2 uv[3];  // texture coordinates (textured materials)
  dvec3 ng;     // unit face normal, front side
  Material m;
  const Texture* texture = nullptr;
};

dvec3 unit_or(const dvec3& v, const dvec3& fallback) {
  const double l = glm::length(v);
  return l > 1e-12 ? v / l : fallback;
}

// The notes' vertex normals for one object (world space, corners already in front-facing
// order): per corner, the normalised sum over the polygons at its vertex (each counted once)
// that bend from the corner's own polygon by at most `crease_deg`, weighted by 1, area or angle.
void smooth(std::vector<Tri>& tris, const std::vector<glm::uvec3>& idx,
            const std::vector<std::uint32_t>& polygon, std::size_t vertices, NormalSource w,
            double crease_deg) {
  const std::size_t nt = tris.size();
  // Each polygon's unit normal and area (the sum over its triangles).
  std::uint32_t np = 0;
  for (std::size_t t = 0; t < nt; ++t) np = std::max(np, polygon[t] + 1);
  std::vector<dvec3> pn(np, dvec3(0.0));
  std::vector<double> parea(np, 0.0);
  for (std::size_t t = 0; t < nt; ++t) {
    const dvec3 c = glm::cross(tris[t].p[1] - tris[t].p[0], tris[t].p[2] - tris[t].p[0]);
    pn[polygon[t]] += c;
    parea[polygon[t]] += 0.5 * glm::length(c);
  }
  for (dvec3& n : pn) n = unit_or(n, dvec3(0.0));
  // Per vertex: the polygons there, each with its weight (its angle at v: summed over its
  // triangles at v).
  struct At {
    std::uint32_t poly;
    double weight;
  };
  std::vector<std::vector<At>> at(vertices);
  for (std::size_t t = 0; t < nt; ++t)
    for (int j = 0; j < 3; ++j) {
      const dvec3 a = tris[t].p[(j + 1) % 3] - tris[t].p[j], b = tris[t].p[(j + 2) % 3] - tris[t].p[j];
      const double angle = std::acos(std::clamp(
          glm::dot(a, b) / (glm::length(a) * glm::length(b)), -1.0, 1.0));
      std::vector<At>& list = at[idx[t][j]];
      auto found = std::find_if(list.begin(), list.end(),
                                [&](const At& x) { return x.poly == polygon[t]; });
      const double weight = w == NormalSource::Area    ? parea[polygon[t]]
                            : w == NormalSource::Angle ? angle
                                                       : 1.0;
      if (found == list.end())
        list.push_back({polygon[t], weight});
      else if (w == NormalSource::Angle)
        found->weight += angle;
    }
  const double cos_crease = std::cos(std::min(crease_deg, 180.0) * kPi / 180.0);
  for (std::size_t t = 0; t < nt; ++t)
    for (int j = 0; j < 3; ++j) {
      const dvec3 own = pn[polygon[t]];
      dvec3 sum(0.0);
      for (const At& a : at[idx[t][j]])
        if (crease_deg >= 180.0 || glm::dot(pn[a.poly], own) >= cos_crease)
          sum += a.weight * pn[a.poly];
      tris[t].n[j] = unit_or(sum, tris[t].ng);
    }
}

// The object's triangles in world space, front faces kept in front under a mirroring transform.
void add_object(const Scene& scene, const Object& o, std::vector<Tri>& out) {
  const Mesh& mesh = o.mesh;
  const glm::dmat4 m = model_matrix(o.transform);
  const glm::dmat3 m3(m);
  const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(m3));
  const bool mirrored = glm::determinant(m3) < 0.0;
  std::vector<Tri> tris;
  std::vector<glm::uvec3> idx;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    glm::uvec3 v = mesh.triangles[t];
    glm::uvec3 nc = mesh.normal_corners.empty() ? v : mesh.normal_corners[t];
    glm::uvec3 uc = mesh.uv_corners.empty() ? v : mesh.uv_corners[t];
    if (mirrored) std::swap(v.y, v.z), std::swap(nc.y, nc.z), std::swap(uc.y, uc.z);
    Tri tri;
    for (int j = 0; j < 3; ++j) tri.p[j] = dvec3(m * glm::dvec4(dvec3(mesh.positions[v[j]]), 1.0));
    tri.ng = unit_or(glm::cross(tri.p[1] - tri.p[0], tri.p[2] - tri.p[0]), dvec3(0, 0, 1));
    // Material: the scene's, else the file's (with its texture), else the default.
    const std::uint32_t fm = mesh.material_of.empty() ? std::uint32_t(-1) : mesh.material_of[t];
    if (o.material >= 0) {
      tri.m = scene.materials[std::size_t(o.material)];
    } else if (fm < mesh.materials.size()) {
      tri.m = mesh.materials[fm];
      if (fm < mesh.textures.size() && mesh.textures[fm]) tri.texture = mesh.textures[fm].get();
    } else {
      tri.m = Material{};
    }
    for (int j = 0; j < 3; ++j) {
      tri.uv[j] = tri.texture && !mesh.uvs.empty() ? dvec2(mesh.uvs[uc[j]]) : dvec2(0.0);
      tri.n[j] = tri.ng;
      if ((o.normals == NormalSource::File || o.normals == NormalSource::Exact) &&
          !mesh.normals.empty())
        tri.n[j] = unit_or(normal_matrix * dvec3(mesh.normals[nc[j]]), tri.ng);
    }
    tris.push_back(tri);
    idx.push_back(v);
  }
  if (o.normals != NormalSource::File && o.normals != NormalSource::Exact) {
    std::vector<std::uint32_t> polygon(tris.size());
    for (std::size_t t = 0; t < tris.size(); ++t)
      polygon[t] = mesh.polygons.empty() ? std::uint32_t(t) : mesh.polygons[t];
    smooth(tris, idx, polygon, mesh.positions.size(), o.normals, o.crease_deg);
  }
  out.insert(out.end(), tris.begin(), tris.end());
}

// Bilinear between texel centres, u right and v up, repeating (texture.h's convention).
dvec3 lookup(const Texture& tex, dvec2 uv) {
  const double x = (uv.x - std::floor(uv.x)) * tex.width - 0.5;
  const double y = (1.0 - (uv.y - std::floor(uv.y))) * tex.height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y), ax = x - fx, ay = y - fy;
  const auto texel = [&](long i, long j) {
    i = ((i % tex.width) + tex.width) % tex.width, j = ((j % tex.height) + tex.height) % tex.height;
    const std::size_t at = (std::size_t(j) * std::size_t(tex.width) + std::size_t(i)) * 3;
    return dvec3(tex.values[at], tex.values[at + 1], tex.values[at + 2]);
  };
  const long i = long(fx), j = long(fy);
  return (1 - ay) * ((1 - ax) * texel(i, j) + ax * texel(i + 1, j)) +
         ay * ((1 - ax) * texel(i, j + 1) + ax * texel(i + 1, j + 1));
}

// The Phong illumination model at P with unit normal N (DESIGN, "Illumination model").
dvec3 illuminate(const SceneFile& file, const Material& m, const dvec3& P, const dvec3& N) {
  const Scene& s = file.scene;
  const dvec3 V = unit_or(s.camera.eye - P, N);
  dvec3 I = dvec3(m.ka) * dvec3(s.ambient);
  for (const LightDesc& l : s.lights) {
    dvec3 L;
    double f = 1.0;
    if (l.directional) {
      L = -glm::normalize(l.direction);
    } else {
      const double d = glm::length(l.position - P);
      if (d <= 0) continue;
      L = (l.position - P) / d;
      const dvec3 c(l.attenuation);
      f = std::min(1.0, 1.0 / (c.x + c.y * d + c.z * d * d));
    }
    const double ndotl = glm::dot(N, L);
    if (ndotl <= 0) continue;
    double cosine;
    if (file.render.specular == SpecularModel::Phong)
      cosine = glm::dot(2.0 * ndotl * N - L, V);
    else
      cosine = glm::dot(N, unit_or(L + V, dvec3(0.0)));
    const double spec = std::pow(std::max(cosine, 0.0), double(m.ns));
    I += f * dvec3(l.intensity) * (dvec3(m.kd) * ndotl + dvec3(m.ks) * spec);
  }
  return I;
}

Material lit_white(Material m) {
  m.ka = m.kd = glm::vec3(1.f), m.ks = glm::vec3(0.f);
  return m;
}
Material specular_only(Material m) {
  m.ka = m.kd = glm::vec3(0.f);
  return m;
}

// One sample's colour on triangle t at barycentrics (b1, b2), hit point P.
dvec3 shade(const SceneFile& s, const Tri& t, double b1, double b2, const dvec3& P) {
  const double b0 = 1 - b1 - b2;
  const bool behind = s.render.two_sided && glm::dot(t.ng, t.p[0] - s.scene.camera.eye) > 0;
  const double sign = behind ? -1.0 : 1.0;
  const dvec3 texel = t.texture ? lookup(*t.texture, b0 * t.uv[0] + b1 * t.uv[1] + b2 * t.uv[2])
                                : dvec3(1.0);
  switch (s.render.shading) {
    case ShadingMode::Flat: {
      const dvec3 c = (t.p[0] + t.p[1] + t.p[2]) / 3.0, n = sign * t.ng;
      if (!t.texture) return illuminate(s, t.m, c, n);
      return texel * illuminate(s, lit_white(t.m), c, n) + illuminate(s, specular_only(t.m), c, n);
    }
    case ShadingMode::Gouraud: {
      dvec3 lit(0.0), spec(0.0);
      const double w[3] = {b0, b1, b2};
      for (int j = 0; j < 3; ++j) {
        const dvec3 n = sign * t.n[j];
        if (t.texture) {
          lit += w[j] * illuminate(s, lit_white(t.m), t.p[j], n);
          spec += w[j] * illuminate(s, specular_only(t.m), t.p[j], n);
        } else {
          lit += w[j] * illuminate(s, t.m, t.p[j], n);
        }
      }
      return t.texture ? texel * lit + spec : lit;
    }
    case ShadingMode::Phong: {
      const dvec3 n = sign * unit_or(b0 * t.n[0] + b1 * t.n[1] + b2 * t.n[2], t.ng);
      Material m = t.m;
      if (t.texture) m.ka = m.kd = glm::vec3(texel);
      return illuminate(s, m, P, n);
    }
  }
  return dvec3(0.0);
}

// Möller–Trumbore: t along o + t·d and the barycentrics of corners 1 and 2.
bool hit(const Tri& tri, const dvec3& o, const dvec3& d, double& t, double& b1, double& b2) {
  const dvec3 e1 = tri.p[1] - tri.p[0], e2 = tri.p[2] - tri.p[0];
  const dvec3 p = glm::cross(d, e2);
  const double det = glm::dot(e1, p);
  if (std::abs(det) < 1e-300) return false;
  const double inv = 1.0 / det;
  const dvec3 s = o - tri.p[0];
  b1 = glm::dot(s, p) * inv;
  if (b1 < 0 || b1 > 1) return false;
  const dvec3 q = glm::cross(s, e1);
  b2 = glm::dot(d, q) * inv;
  if (b2 < 0 || b1 + b2 > 1) return false;
  t = glm::dot(e2, q) * inv;
  return t > 0;
}

}  // namespace

// M = T · Rz · Ry · Rx · S (DESIGN: the transform's order), angles in degrees.
glm::dmat4 model_matrix(const TransformDesc& t) {
  const auto rot = [](double deg, int axis) {
    const double a = deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
    glm::dmat4 r(1.0);
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;  // x: (y, z); y: (z, x); z: (x, y)
    r[i][i] = c, r[j][j] = c, r[i][j] = s, r[j][i] = -s;  // column-major: r[col][row]
    return r;
  };
  glm::dmat4 tr(1.0), sc(1.0);
  tr[3] = glm::dvec4(t.translate, 1.0);
  sc[0][0] = t.scale.x, sc[1][1] = t.scale.y, sc[2][2] = t.scale.z;
  return tr * rot(t.rotate_deg.z, 2) * rot(t.rotate_deg.y, 1) * rot(t.rotate_deg.x, 0) * sc;
}


Image render(const SceneFile& file, double edge_eps) {
  const Scene& scene = file.scene;
  std::vector<Tri> tris;
  for (const Object& o : scene.objects) add_object(scene, o, tris);
  const CameraDesc& c = scene.camera;
  const dvec3 forward = glm::normalize(c.look_at - c.eye);
  const dvec3 right = glm::normalize(glm::cross(forward, c.up));
  const dvec3 up = glm::cross(right, forward);
  const int w = scene.image.width, h = scene.image.height;
  const double tan_half = std::tan(c.fov_y_deg * kPi / 360.0), aspect = double(w) / h;
  const int k = int(std::lround(std::sqrt(double(file.render.spp))));
  Image out;
  out.width = w, out.height = h;
  out.pixels.assign(std::size_t(w) * h, dvec3(0.0));
  out.ambiguous.assign(std::size_t(w) * h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      dvec3 sum(0.0);
      int unsure = 0;
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
          const double px = x + (i + 0.5) / k, py = y + (j + 0.5) / k;
          const double nx = 2 * px / w - 1, ny = 1 - 2 * py / h;
          const dvec3 d = forward + right * (nx * tan_half * aspect) + up * (ny * tan_half);
          double best = std::numeric_limits<double>::infinity(), second = best, bb1 = 0, bb2 = 0;
          const Tri* nearest = nullptr;
          for (const Tri& tri : tris) {
            double t, b1, b2;
            if (!hit(tri, c.eye, d, t, b1, b2)) continue;
            if (t < best) {
              second = best, best = t, bb1 = b1, bb2 = b2, nearest = &tri;
            } else if (t < second) {
              second = t;
            }
          }
          if (!nearest) {
            sum += dvec3(scene.image.background);
            continue;
          }
          const double b0 = 1 - bb1 - bb2;
          if (std::min({b0, bb1, bb2}) < edge_eps || second - best < edge_eps * best) ++unsure;
          sum += shade(file, *nearest, bb1, bb2, c.eye + best * d);
        }
      out.pixels[std::size_t(y) * w + x] = sum / double(k * k);
      out.ambiguous[std::size_t(y) * w + x] = unsure;
    }
  return out;
}

}  // namespace shadelab::oracle
