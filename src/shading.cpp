#include "shadelab/shading.h"

#include <cmath>

namespace shadelab {

namespace {

// An interpolated normal shorter than this has cancelled (opposite vertex normals): its
// direction is noise, so the face normal stands in.
constexpr float kMinInterpolatedNormal = 1e-6f;

template <SpecularModel kSpecular>
glm::vec3 illuminate_with(const Material& m, const Lighting& lighting, const glm::vec3& P,
                          const glm::vec3& N) {
  glm::vec3 I = m.ka * lighting.ambient;
  const float dist_eye = glm::length(P);
  const glm::vec3 V = dist_eye > 0.f ? -P / dist_eye : N;
  const bool specular = m.ks.x != 0.f || m.ks.y != 0.f || m.ks.z != 0.f;
  for (const Light& light : lighting.lights) {
    glm::vec3 L;
    float f = 1.f;
    if (light.directional) {
      L = light.to_light;
    } else {
      const glm::vec3 d = light.position - P;
      const float dist = glm::length(d);
      if (!(dist > 0.f)) continue;  // the light sits on the point: no direction to light from
      L = d / dist;
      const glm::vec3& c = light.attenuation;
      f = std::min(1.f, 1.f / (c.x + c.y * dist + c.z * dist * dist));
    }
    const float ndotl = glm::dot(N, L);
    if (!(ndotl > 0.f)) continue;  // kd·max(N·L, 0) and [N·L > 0] are both zero
    glm::vec3 term = m.kd * ndotl;
    if (specular) {
      float cosine;
      if constexpr (kSpecular == SpecularModel::Phong) {
        const glm::vec3 R = 2.f * ndotl * N - L;
        cosine = glm::dot(R, V);
      } else {
        const glm::vec3 H = L + V;
        const float len = glm::length(H);
        cosine = len > 0.f ? glm::dot(N, H) / len : 0.f;
      }
      term += m.ks * std::pow(std::max(cosine, 0.f), m.ns);
    }
    I += f * light.intensity * term;
  }
  return I;
}

template <ShadingMode kMode>
void shade_mode(const PreparedScene& ps, const Hit* hits, std::size_t n, glm::vec3* out) {
  const Lighting& lighting = ps.lighting;
  for (std::size_t i = 0; i < n; ++i) {
    const Hit& h = hits[i];
    if (h.prim == Hit::kMiss) {
      out[i] = ps.background;
      continue;
    }
    if constexpr (kMode == ShadingMode::Flat) {
      out[i] = ps.face_colour[h.prim];
    } else {
      const float b0 = 1.f - h.b1 - h.b2;
      const glm::uvec3 s = ps.shade_corners[h.prim];
      const bool back = !ps.back_facing.empty() && ps.back_facing[h.prim];
      if constexpr (kMode == ShadingMode::Gouraud) {
        const std::vector<glm::vec3>& c = back ? ps.vertex_colour_back : ps.vertex_colour;
        out[i] = b0 * c[s.x] + h.b1 * c[s.y] + h.b2 * c[s.z];
      } else {
        const glm::uvec3 t = ps.triangles[h.prim];
        const glm::vec3 P = b0 * ps.positions[t.x] + h.b1 * ps.positions[t.y] + h.b2 * ps.positions[t.z];
        glm::vec3 N = b0 * ps.vertex_normals[s.x] + h.b1 * ps.vertex_normals[s.y] +
                      h.b2 * ps.vertex_normals[s.z];
        const float len = glm::length(N);
        N = len > kMinInterpolatedNormal ? N / len : face_normal(ps, h.prim);
        if (back) N = -N;
        out[i] = illuminate(ps.materials[ps.material_of[h.prim]], lighting, P, N);
      }
    }
  }
}

}  // namespace

glm::vec3 illuminate(const Material& m, const Lighting& lighting, const glm::vec3& P, const glm::vec3& N) {
  return lighting.specular == SpecularModel::Phong
             ? illuminate_with<SpecularModel::Phong>(m, lighting, P, N)
             : illuminate_with<SpecularModel::Blinn>(m, lighting, P, N);
}

glm::vec3 face_normal(const PreparedScene& ps, std::uint32_t prim) {
  const glm::uvec3 t = ps.triangles[prim];
  const glm::dvec3 a(ps.positions[t.x]), b(ps.positions[t.y]), c(ps.positions[t.z]);
  return glm::vec3(glm::normalize(glm::cross(b - a, c - a)));
}

void shade_samples(const PreparedScene& ps, const Hit* hits, std::size_t n, glm::vec3* out) {
  switch (ps.mode) {
    case ShadingMode::Flat: return shade_mode<ShadingMode::Flat>(ps, hits, n, out);
    case ShadingMode::Gouraud: return shade_mode<ShadingMode::Gouraud>(ps, hits, n, out);
    case ShadingMode::Phong: return shade_mode<ShadingMode::Phong>(ps, hits, n, out);
  }
}

}  // namespace shadelab
