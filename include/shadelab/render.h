// One frame of a prepared scene with the chosen core: the one place that knows both cores.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "shadelab/image.h"
#include "shadelab/scene.h"
#include "shadelab/shading.h"

namespace shadelab {

struct FrameOptions {
  Core core = Core::Raycast;
  Interp interp = Interp::Perspective;  // scanline only
  int threads = 0;                      // 0: all cores
  bool progress = false;                // a progress bar on stderr (if it is a terminal)
  bool record_prims = false;            // keep the triangle each sample saw (not the reference)
  const Scene* scene = nullptr;         // the reference core needs the true surfaces
};

struct Frame {
  Image image;
  double build_seconds = 0;   // the ray-cast core's BVH; the scanline core builds nothing ahead
  double render_seconds = 0;  // the frame alone: every sample traced or rasterized, and shaded
  std::vector<std::uint32_t> prims;  // with record_prims: W·H·spp, image_sample_index order
  int threads = 1;
};

Frame render_frame(const PreparedScene& ps, const FrameOptions& options);

// Frames of one prepared scene by one core (ray-cast or scanline) in the steady state: the core
// (its BVH, its buffers) and the framebuffer are kept from frame to frame, and a warm-up frame
// is rendered first, as the benchmarks do. For timing repeated frames.
class FrameRenderer {
 public:
  FrameRenderer(const PreparedScene& ps, const FrameOptions& options);
  ~FrameRenderer();
  // One frame; returns its seconds. With `prims` (W·H·spp), records each sample's triangle.
  double render(std::uint32_t* prims = nullptr);
  const Image& image() const { return image_; }

 private:
  struct Cores;
  std::unique_ptr<Cores> cores_;
  int threads_;
  Image image_;
};

}  // namespace shadelab
