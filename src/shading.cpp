#include "shadelab/shading.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

namespace shadelab {

namespace {

// An interpolated normal shorter than this has cancelled (opposite vertex normals): its
// direction is noise, so the face normal stands in.
constexpr float kMinInterpolatedNormal = 1e-6f;

// Samples the Phong path shades together: one AVX-512 vector of floats.
constexpr int kLanes = 16;

// max(x, 0)^ns, branch-free so that it vectorises: 2^(ns·log2 x) with log2 from the atanh
// series (|s| ≤ 0.172: the first term left out is below 1e-9) and 2^f from its Taylor series
// about ½ (the first term left out is below 6e-9), so the relative error is ~1e-7 where the value
// matters. Results below 2^-126 are 0, as FTZ would make them: no denormal ever reaches a sum.
// (libmvec's powf sends such lanes, and x = 0, to a scalar slow path.) x ≤ 0 gives 0, or 1 when
// ns = 0, as max(x, 0)^0 = 1.
__attribute__((always_inline)) inline float specular_power(float x, float ns) {
  const bool positive = x > 0.f;
  const float xs = positive ? x : 1.f;
  const std::uint32_t bits = __builtin_bit_cast(std::uint32_t, xs);
  // xs = m·2^e with m in [√½, √2)
  int e = int((bits >> 23) & 0xff) - 127;
  float m = __builtin_bit_cast(float, (bits & 0x007fffffu) | 0x3f800000u);
  const bool above = m > 1.41421356f;
  m = above ? m * 0.5f : m;
  e += above ? 1 : 0;
  const float t = (m - 1.f) / (m + 1.f), t2 = t * t;
  const float ln_m =
      2.f * t * (1.f + t2 * (1.f / 3 + t2 * (1.f / 5 + t2 * (1.f / 7 + t2 * (1.f / 9)))));
  const float log2x = float(e) + ln_m * 1.44269504f;
  const float y0 = ns * log2x;  // clamped with selects: fminf/fmaxf do not vectorise
  const float y = y0 < -127.f ? -127.f : (y0 > 127.f ? 127.f : y0);
  const float n = std::floor(y);
  const float f = y - n - 0.5f;  // 2^y = 2^n · √2 · 2^f, |f| ≤ ½
  const float a = f * 0.693147181f;
  const float p =
      1.f +
      a * (1.f +
           a * (0.5f + a * (1.f / 6 + a * (1.f / 24 +
                                           a * (1.f / 120 + a * (1.f / 720 + a * (1.f / 5040)))))));
  const int ni = int(n);
  const std::uint32_t scale_bits = std::uint32_t(ni > -127 ? ni + 127 : 0)
                                   << 23;  // 2^n, 0 below 2^-126
  const float scale = __builtin_bit_cast(float, scale_bits);
  const float value = p * 1.41421356f * scale;  // scale is 0 below 2^-126
  const float at_zero = ns == 0.f ? 1.f : 0.f;
  return positive ? value : at_zero;
}

// One light's term of the model at one point, added to (r, g, b): the single transcription of
//   f·I_l·( kd·max(N·L, 0) + [N·L > 0]·ks·max(R·V, 0)^ns )   (or N·H for Blinn)
// that every shading path uses. Plain floats, no branches on data, so that `omp simd` loops
// can run it over many samples at once.
template <bool kDirectional, SpecularModel kSpecular, bool kWithSpecular = true>
inline void add_light(const Light& light, float px, float py, float pz, float nx, float ny,
                      float nz, float vx, float vy, float vz, float kdr, float kdg, float kdb,
                      float ksr, float ksg, float ksb, float ns, float& r, float& g, float& b) {
  float lx, ly, lz, f;
  bool valid;
  if constexpr (kDirectional) {
    lx = light.to_light.x, ly = light.to_light.y, lz = light.to_light.z;
    f = 1.f;
    valid = true;
  } else {
    const float dx = light.position.x - px, dy = light.position.y - py, dz = light.position.z - pz;
    const float dist = std::sqrt(dx * dx + dy * dy + dz * dz);
    valid = dist > 0.f;  // a light on the point has no direction to light from
    const float inv = 1.f / (valid ? dist : 1.f);  // (no division under a condition: it vectorises)
    lx = dx * inv, ly = dy * inv, lz = dz * inv;
    const glm::vec3& c = light.attenuation;
    const float fa = 1.f / (c.x + c.y * dist + c.z * dist * dist);
    f = fa < 1.f ? fa : 1.f;  // min(1, …) as a select: std::min vectorises less readily
  }
  const float ndotl = nx * lx + ny * ly + nz * lz;
  float cosine = 0.f;
  if constexpr (!kWithSpecular) {
    // ks = 0: the specular term is zero, and not computed
  } else if constexpr (kSpecular == SpecularModel::Phong) {
    const float t = 2.f * ndotl;  // R = 2(N·L)N − L
    cosine = (t * nx - lx) * vx + (t * ny - ly) * vy + (t * nz - lz) * vz;
  } else {
    const float hx = lx + vx, hy = ly + vy, hz = lz + vz;
    const float len = std::sqrt(hx * hx + hy * hy + hz * hz);
    cosine = len > 0.f ? (nx * hx + ny * hy + nz * hz) / (len > 0.f ? len : 1.f) : 0.f;
  }
  const float spec = kWithSpecular ? specular_power(cosine > 0.f ? cosine : 0.f, ns) : 0.f;
  // kd·max(N·L, 0) and [N·L > 0] are both zero unless N·L > 0.
  const float w = (valid & (ndotl > 0.f)) ? f : 0.f;  // & not &&: no branch
  r += w * light.intensity.x * (kdr * ndotl + ksr * spec);
  g += w * light.intensity.y * (kdg * ndotl + ksg * spec);
  b += w * light.intensity.z * (kdb * ndotl + ksb * spec);
}

template <SpecularModel kSpecular>
glm::vec3 illuminate_with(const Material& m, const Lighting& lighting, const glm::vec3& P,
                          const glm::vec3& N) {
  const float dist_eye = glm::length(P);
  const glm::vec3 V = dist_eye > 0.f ? -P / dist_eye : N;
  float r = m.ka.x * lighting.ambient.x, g = m.ka.y * lighting.ambient.y,
        b = m.ka.z * lighting.ambient.z;
  const bool specular = m.ks.x != 0.f || m.ks.y != 0.f || m.ks.z != 0.f;
  for (const Light& light : lighting.lights) {
    const auto add = [&](auto directional, auto with_specular) {
      add_light<decltype(directional)::value, kSpecular, decltype(with_specular)::value>(
          light, P.x, P.y, P.z, N.x, N.y, N.z, V.x, V.y, V.z, m.kd.x, m.kd.y, m.kd.z, m.ks.x,
          m.ks.y, m.ks.z, m.ns, r, g, b);
    };
    using yes = std::true_type;
    using no = std::false_type;
    if (light.directional)
      specular ? add(yes{}, yes{}) : add(yes{}, no{});
    else
      specular ? add(no{}, yes{}) : add(no{}, no{});
  }
  return {r, g, b};
}

// Phong: the model at every sample. Samples are gathered kLanes at a time into arrays (the
// interpolated point and normal, the material), then the model runs over the lanes in `omp
// simd` loops, one light at a time.
template <SpecularModel kSpecular>
void shade_phong(const PreparedScene& ps, const Hit* hits, std::size_t n, glm::vec3* out) {
  const Lighting& lighting = ps.lighting;
  const bool two_sided = !ps.back_facing.empty();
  alignas(64) float px[kLanes], py[kLanes], pz[kLanes], nx[kLanes], ny[kLanes], nz[kLanes];
  alignas(64) float kar[kLanes], kag[kLanes], kab[kLanes], kdr[kLanes], kdg[kLanes], kdb[kLanes];
  alignas(64) float ksr[kLanes], ksg[kLanes], ksb[kLanes], ns[kLanes];
  alignas(64) float r[kLanes], g[kLanes], b[kLanes], vx[kLanes], vy[kLanes], vz[kLanes];
  alignas(64) float sign[kLanes];
  std::uint32_t material[kLanes];
  for (std::size_t first = 0; first < n; first += kLanes) {
    const int lanes = int(std::min<std::size_t>(kLanes, n - first));
    // Gather: the interpolated point and (unnormalised) normal, the side, the material.
    std::uint32_t shared = std::uint32_t(-1);  // the block's one material, if it has one
    bool uniform = true;
    for (int i = 0; i < kLanes; ++i) {
      const Hit& h = hits[first + std::min(i, lanes - 1)];
      glm::vec3 P(0.f, 0.f, -1.f), N(0.f, 0.f, 1.f);
      float side = 1.f;
      material[i] = std::uint32_t(-1);  // a miss: any material will do
      if (i < lanes && h.prim != Hit::kMiss) {
        const float b0 = 1.f - h.b1 - h.b2;
        const glm::uvec3 t = ps.triangles[h.prim], s = ps.shade_corners[h.prim];
        P = b0 * ps.positions[t.x] + h.b1 * ps.positions[t.y] + h.b2 * ps.positions[t.z];
        N = b0 * ps.vertex_normals[s.x] + h.b1 * ps.vertex_normals[s.y] +
            h.b2 * ps.vertex_normals[s.z];
        side = two_sided && ps.back_facing[h.prim] ? -1.f : 1.f;
        material[i] = ps.material_of[h.prim];
        if (shared == std::uint32_t(-1)) shared = material[i];
        uniform = uniform && material[i] == shared;
      }
      px[i] = P.x, py[i] = P.y, pz[i] = P.z, nx[i] = N.x, ny[i] = N.y, nz[i] = N.z, sign[i] = side;
    }
    // The material per lane: most blocks lie on one, broadcast in a few vector stores.
    bool any_specular = false;  // a block of ks = 0 materials skips the specular term
    const auto has_specular = [](const Material& m) {
      return m.ks.x != 0.f || m.ks.y != 0.f || m.ks.z != 0.f;
    };
    if (uniform) {
      const Material& m = ps.materials[shared == std::uint32_t(-1) ? 0 : shared];
      any_specular = has_specular(m);
#pragma omp simd
      for (int i = 0; i < kLanes; ++i) {
        kar[i] = m.ka.x, kag[i] = m.ka.y, kab[i] = m.ka.z, kdr[i] = m.kd.x, kdg[i] = m.kd.y,
        kdb[i] = m.kd.z;
        ksr[i] = m.ks.x, ksg[i] = m.ks.y, ksb[i] = m.ks.z, ns[i] = m.ns;
      }
    } else {
      for (int i = 0; i < kLanes; ++i) {
        const Material& m = ps.materials[material[i] == std::uint32_t(-1) ? shared : material[i]];
        kar[i] = m.ka.x, kag[i] = m.ka.y, kab[i] = m.ka.z, kdr[i] = m.kd.x, kdg[i] = m.kd.y,
        kdb[i] = m.kd.z;
        ksr[i] = m.ks.x, ksg[i] = m.ks.y, ksb[i] = m.ks.z, ns[i] = m.ns;
        any_specular = any_specular || has_specular(m);
      }
    }
    // Normalise (seen from behind: −N); V = −P/|P|; the ambient term.
    bool cancelled = false;
#pragma omp simd reduction(|| : cancelled)
    for (int i = 0; i < kLanes; ++i) {
      const float len = std::sqrt(nx[i] * nx[i] + ny[i] * ny[i] + nz[i] * nz[i]);
      const bool ok = len > kMinInterpolatedNormal;
      cancelled = cancelled || !ok;
      const float k = sign[i] / (ok ? len : 1.f);
      nx[i] *= k, ny[i] *= k, nz[i] *= k;
      const float d = std::sqrt(px[i] * px[i] + py[i] * py[i] + pz[i] * pz[i]);
      const float inv = -1.f / (d > 0.f ? d : 1.f);
      vx[i] = d > 0.f ? px[i] * inv : nx[i];
      vy[i] = d > 0.f ? py[i] * inv : ny[i];
      vz[i] = d > 0.f ? pz[i] * inv : nz[i];
      r[i] = kar[i] * lighting.ambient.x, g[i] = kag[i] * lighting.ambient.y,
      b[i] = kab[i] * lighting.ambient.z;
    }
    if (cancelled) {
      // Rare: a normal that cancelled takes its face's (and V, should the eye sit on P).
      for (int i = 0; i < lanes; ++i) {
        const Hit& h = hits[first + i];
        if (h.prim == Hit::kMiss) continue;
        const float len2 = nx[i] * nx[i] + ny[i] * ny[i] + nz[i] * nz[i];
        if (len2 > kMinInterpolatedNormal * kMinInterpolatedNormal) continue;
        const glm::vec3 N = sign[i] * face_normal(ps, h.prim);
        nx[i] = N.x, ny[i] = N.y, nz[i] = N.z;
        if (px[i] == 0.f && py[i] == 0.f && pz[i] == 0.f) vx[i] = N.x, vy[i] = N.y, vz[i] = N.z;
      }
    }
    for (const Light& light : lighting.lights) {
      const auto add = [&](auto directional, auto with_specular) {
        const Light l = light;  // a local copy: its loads cannot alias the lanes' stores
#pragma omp simd
        for (int i = 0; i < kLanes; ++i)
          add_light<decltype(directional)::value, kSpecular, decltype(with_specular)::value>(
              l, px[i], py[i], pz[i], nx[i], ny[i], nz[i], vx[i], vy[i], vz[i], kdr[i], kdg[i],
              kdb[i], ksr[i], ksg[i], ksb[i], ns[i], r[i], g[i], b[i]);
      };
      using yes = std::true_type;
      using no = std::false_type;
      if (light.directional)
        any_specular ? add(yes{}, yes{}) : add(yes{}, no{});
      else
        any_specular ? add(no{}, yes{}) : add(no{}, no{});
    }
    for (int i = 0; i < lanes; ++i)
      out[first + i] =
          hits[first + i].prim == Hit::kMiss ? ps.background : glm::vec3(r[i], g[i], b[i]);
  }
}

void shade_flat(const PreparedScene& ps, const Hit* hits, std::size_t n, glm::vec3* out) {
  for (std::size_t i = 0; i < n; ++i)
    out[i] = hits[i].prim == Hit::kMiss ? ps.background : ps.face_colour[hits[i].prim];
}

void shade_gouraud(const PreparedScene& ps, const Hit* hits, std::size_t n, glm::vec3* out) {
  const bool two_sided = !ps.back_facing.empty();
  for (std::size_t i = 0; i < n; ++i) {
    const Hit& h = hits[i];
    if (h.prim == Hit::kMiss) {
      out[i] = ps.background;
      continue;
    }
    const float b0 = 1.f - h.b1 - h.b2;
    const glm::uvec3 s = ps.shade_corners[h.prim];
    const std::vector<glm::vec3>& c =
        two_sided && ps.back_facing[h.prim] ? ps.vertex_colour_back : ps.vertex_colour;
    out[i] = b0 * c[s.x] + h.b1 * c[s.y] + h.b2 * c[s.z];
  }
}

}  // namespace

glm::vec3 illuminate(const Material& m, const Lighting& lighting, const glm::vec3& P,
                     const glm::vec3& N) {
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
    case ShadingMode::Flat:
      return shade_flat(ps, hits, n, out);
    case ShadingMode::Gouraud:
      return shade_gouraud(ps, hits, n, out);
    case ShadingMode::Phong:
      return ps.lighting.specular == SpecularModel::Phong
                 ? shade_phong<SpecularModel::Phong>(ps, hits, n, out)
                 : shade_phong<SpecularModel::Blinn>(ps, hits, n, out);
  }
}

}  // namespace shadelab
