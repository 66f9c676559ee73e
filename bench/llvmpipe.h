// The baseline a user would pick instead of a hand-made scanline renderer: Mesa's llvmpipe,
// through OSMesa, drawing the same mesh from vertex buffers with 2 threads (LP_NUM_THREADS).
// Gouraud: fixed-function GL lighting, GL_SMOOTH, local viewer. Phong: a GLSL program that
// evaluates shadelab's illumination model per fragment, optionally with a shadow cube map.
#pragma once

#include <memory>

#include "shadelab/prepare.h"

namespace shadelab::bench {

class Llvmpipe {
 public:
  // Call before the first context: llvmpipe reads LP_NUM_THREADS when it starts.
  static void set_threads(int threads);

  // `ps` must carry vertex normals (prepared for Phong). Draws in `mode` (Gouraud or Phong).
  // With `shadow_map` N > 0 (Phong only): the first shadowing light (a point light) casts
  // shadows from a cube map of N² faces holding the distance to the light, rendered every frame
  // (six passes) and looked up per fragment, biased by a texel's width there times 1 + tan θ.
  Llvmpipe(const PreparedScene& ps, ShadingMode mode, int width, int height, int shadow_map = 0);
  ~Llvmpipe();

  // One frame, glFinish included.
  void draw();
  // The first frame: buffer upload, shader compilation, llvmpipe's JIT. Timed apart.
  double first_frame_seconds() const { return first_frame_seconds_; }
  // The colour at (x, y), row 0 at the top, as 8-bit sRGB-less RGB (for a sanity check).
  glm::vec3 pixel(int x, int y) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double first_frame_seconds_ = 0;
};

}  // namespace shadelab::bench
