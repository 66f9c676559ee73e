// The renderer's knobs — the core, the shading mode, the samples, the threads, the shadow maps —
// and the enumerations a user names (names.h gives their names): what a scene's [render] table
// and the command line's flags set (docs/scene-format.md, docs/cli.md), and what a frame is
// rendered with. Plain values: every layer may read them.
#pragma once

#include <functional>
#include <string>

namespace shadelab {

// Told a long job's progress as it goes (Progress, src/base/progress.h): a stage's title and the
// fraction of it done, from any of its threads, one call at a time; it must not throw.
using ProgressWatch = std::function<void(const std::string& stage, double fraction)>;

enum class ShadingMode { Flat, Gouraud, Phong };
enum class SpecularModel { Phong, Blinn };
enum class Core { Raycast, Scanline, Reference };  // reference: the true surfaces (reference.h)
enum class Interp { Perspective, Screen };         // scanline core: attribute interpolation
// The ray-cast core's BVH: Embree's build quality, or auto (raycast.h: chosen from the work).
enum class BvhQuality { Auto, Low, Medium, High };
// The scanline core's shadow-map lookup: one depth test, or percentage-closer filtering.
enum class ShadowFilter { None, Pcf };

// How a morph moves from its first frame to its last: s = t, or s = 3t² − 2t³ (at rest at both).
enum class Ease { Linear, Smoothstep };

// The sizes a shadow map's face may have (render.shadow_map, --shadow-map).
constexpr int kMinShadowMap = 16, kMaxShadowMap = 16384;
// The most lights that may cast shadows in one scene.
constexpr int kMaxShadowLights = 8;

struct RenderOptions {
  Core core = Core::Raycast;
  ShadingMode shading = ShadingMode::Phong;
  SpecularModel specular = SpecularModel::Phong;
  Interp interp = Interp::Perspective;
  BvhQuality bvh_quality = BvhQuality::Auto;
  bool two_sided = true;
  int spp = 1;      // a square k², at most kMaxSpp
  int threads = 0;  // 0: all cores
  // Shadows (lights with shadows = true): the scanline core's shadow maps, each face
  // shadow_map² texels; the depth bias in texels of the map at the receiver, constant plus
  // slope-scaled (times tan θ, θ between the surface and the light); and the filter, none or
  // percentage-closer over shadow_pcf × shadow_pcf texels. The ray-cast and reference cores
  // trace occlusion rays and use none of these.
  int shadow_map = 2048;
  double shadow_bias = 1.0, shadow_slope_bias = 1.0;
  ShadowFilter shadow_filter = ShadowFilter::None;
  int shadow_pcf = 3;
};

}  // namespace shadelab
