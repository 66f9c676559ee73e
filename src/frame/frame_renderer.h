// The frame loop: frames of a prepared scene with any core. The one place that knows the cores,
// and the one loop they all run in — tile schedule, shading, box filter, progress, the record of
// what each sample saw, timing.
#pragma once

#include <memory>

#include "base/progress.h"
#include "frame/film.h"
#include "shadelab/render.h"
#include "tile/kernel.h"

namespace shadelab {

// Each pixel of `film` (every process's samples composited) averaged by resolve_tile, as the
// frame loop resolves its tiles: the pixels are those of the frame the samples came from, to
// the bit.
Image resolve_film(const SampleFilm& film, int threads);

// The core `options` names, built over `ps` (the reference also needs options.scene). Throws
// RunError (Embree) or InputError (a scene the reference cannot render).
std::unique_ptr<TileKernel> make_kernel(const PreparedScene& ps, const FrameOptions& options);

// Where a frame's time went, in seconds: the core's begin_frame (wall time: the scanline core's
// projection, clipping and binning; nothing for the ray-cast core), then the tiles' stages as
// thread-seconds summed over the threads and divided by their number — comparable to wall
// time, and summing with `begin` to about the frame's.
struct FrameStages {
  double begin = 0, trace = 0, shadow = 0, shade = 0, resolve = 0;
};

// Frames of one prepared scene by one core: the core (its BVH, its bins) and the framebuffers
// are kept from frame to frame, and made before the first frame (build_seconds, setup_seconds).
// With `warm_up`, a first frame is rendered untimed, as the benchmarks do, so that later frames
// are the steady state.
class FrameRenderer {
 public:
  FrameRenderer(const PreparedScene& ps, const FrameOptions& options, bool warm_up);
  // With a core made elsewhere (the bench keeps one BVH for several resolutions).
  FrameRenderer(const PreparedScene& ps, std::shared_ptr<TileKernel> kernel, int threads,
                bool warm_up);
  ~FrameRenderer();
  // One frame; returns its seconds. With `prims` (W·H·spp), records what each sample saw: the
  // triangle (the reference: the object), kMiss for nothing.
  double render(Progress& progress, std::uint32_t* prims = nullptr);
  double render(std::uint32_t* prims = nullptr);
  double build_seconds() const { return build_seconds_; }
  double setup_seconds() const { return setup_seconds_; }
  int tile_size() const { return kernel_->tile_size(); }
  // TileKernel::movable and update_positions: the next frame's positions are in place.
  bool movable() const { return kernel_->movable(); }
  double update_positions() { return kernel_->update_positions(); }
  int threads() const { return threads_; }
  const Image& image() const { return buffers_.image; }
  Image take_image() { return std::move(buffers_.image); }
  // Times each stage of every tile from now on (two clock reads a stage a tile, ~1 % of a
  // frame), into stages(): the last frame's.
  void time_stages(bool on) { time_stages_ = on; }
  // Records each sample's visibility of each shadowing light into `out` (Frame::shadows'
  // layout) from now on; nullptr stops.
  void record_shadows(float* out) { shadows_out_ = out; }
  const FrameStages& stages() const { return stages_; }

 private:
  void setup(bool warm_up);
  void reserve_buffers();  // FrameBuffers::reserve for ps_'s camera and samples
  void record_shadows_of(const Tile& tile, const TileHits& hits) const;

  const PreparedScene& ps_;
  std::shared_ptr<TileKernel> kernel_;
  int threads_;
  double build_seconds_ = 0, setup_seconds_ = 0;
  FrameBuffers buffers_;
  bool time_stages_ = false;
  float* shadows_out_ = nullptr;
  FrameStages stages_;
  FrameShare share_;
};

}  // namespace shadelab
