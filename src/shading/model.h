// The Phong illumination model of the course notes, one light's term at a time over plain
// lane values: the single transcription of the model that every shading path uses (shading.cpp,
// prepare.cpp through illuminate), kept branch-free so that `omp simd` loops run it over many
// samples at once.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

#include <glm/glm.hpp>

#include "shadelab/material.h"
#include "shadelab/prepare.h"

namespace shadelab::model {

// One lane's surface point, unit normal and unit direction to the eye (camera-relative).
struct LaneSurface {
  float px, py, pz, nx, ny, nz, vx, vy, vz;
};
// One lane's diffuse and specular reflectance and exponent.
struct LaneReflectance {
  float kdr, kdg, kdb, ksr, ksg, ksb, ns;
};
// Where one lane's colour is summed, light by light.
struct LaneRgb {
  float &r, &g, &b;
};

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

// One light's term of the model at one point, added to `out`: the single transcription of
//   f·I_l·( kd·max(N·L, 0) + [N·L > 0]·ks·max(R·V, 0)^ns )   (or N·H for Blinn)
// that every shading path uses. Plain floats, no branches on data, so that `omp simd` loops
// can run it over many samples at once.
// `visible`: the sample's visibility of the light (1 for a light that casts no shadow).
template <bool kDirectional, SpecularModel kSpecular, bool kWithSpecular = true>
inline void add_light(const Light& light, const LaneSurface& at, const LaneReflectance& k,
                      float visible, LaneRgb out) {
  const float px = at.px, py = at.py, pz = at.pz, nx = at.nx, ny = at.ny, nz = at.nz;
  const float vx = at.vx, vy = at.vy, vz = at.vz;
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
  const float spec = kWithSpecular ? specular_power(cosine > 0.f ? cosine : 0.f, k.ns) : 0.f;
  // kd·max(N·L, 0) and [N·L > 0] are both zero unless N·L > 0.
  const float w = (valid & (ndotl > 0.f)) ? f * visible : 0.f;  // & not &&: no branch
  out.r += w * light.intensity.x * (k.kdr * ndotl + k.ksr * spec);
  out.g += w * light.intensity.y * (k.kdg * ndotl + k.ksg * spec);
  out.b += w * light.intensity.z * (k.kdb * ndotl + k.ksb * spec);
}

// Calls add(directional, with_specular) with each as std::true_type or std::false_type, so that
// each of add_light's four forms is compiled apart and the lane loops carry no branch on them.
template <class Add>
inline void for_light_kind(bool directional, bool with_specular, Add&& add) {
  using yes = std::true_type;
  using no = std::false_type;
  if (directional)
    with_specular ? add(yes{}, yes{}) : add(yes{}, no{});
  else
    with_specular ? add(no{}, yes{}) : add(no{}, no{});
}

// The model at one point: ambient, then every light (`visible`: per shadowing light, or null).
template <SpecularModel kSpecular>
glm::vec3 illuminate_with(const Material& m, const Lighting& lighting, const glm::vec3& P,
                          const glm::vec3& N, const float* visible) {
  const float dist_eye = glm::length(P);
  const glm::vec3 V = dist_eye > 0.f ? -P / dist_eye : N;
  float r = m.ka.x * lighting.ambient.x, g = m.ka.y * lighting.ambient.y,
        b = m.ka.z * lighting.ambient.z;
  const bool specular = m.ks.x != 0.f || m.ks.y != 0.f || m.ks.z != 0.f;
  for (const Light& light : lighting.lights) {
    const auto add = [&](auto directional, auto with_specular) {
      add_light<decltype(directional)::value, kSpecular, decltype(with_specular)::value>(
          light, {P.x, P.y, P.z, N.x, N.y, N.z, V.x, V.y, V.z},
          {m.kd.x, m.kd.y, m.kd.z, m.ks.x, m.ks.y, m.ks.z, m.ns},
          visible && light.shadows ? visible[light.shadow_index] : 1.f, {r, g, b});
    };
    for_light_kind(light.directional, specular, add);
  }
  return {r, g, b};
}

}  // namespace shadelab::model
