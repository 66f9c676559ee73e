// The frame loop: one frame of a prepared scene with any core. The one place that knows the
// cores, and the one loop they all run in — tile schedule, shading, box filter, progress, the
// record of what each sample saw, timing.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "shadelab/film.h"
#include "shadelab/image.h"
#include "shadelab/kernel.h"
#include "shadelab/prepare.h"
#include "shadelab/progress.h"
#include "shadelab/scene.h"

namespace shadelab {

struct FrameOptions {
  Core core = Core::Raycast;
  Interp interp = Interp::Perspective;  // scanline only
  int threads = 0;                      // 0: all cores
  bool progress = false;                // a progress bar on stderr (if it is a terminal)
  bool record_prims = false;            // keep the triangle each sample saw (not the reference)
  const Scene* scene = nullptr;         // the reference core needs the true surfaces
  int repeat = 1;                       // frames rendered: the first a warm-up (Frame)
  BvhQuality bvh = BvhQuality::Auto;    // ray-cast only
  bool refittable = false;              // ray-cast only: a BVH for RaycastCore::update_positions
  // This process renders the tiles whose index i has i % tile_parts == tile_part and leaves the
  // others' pixels 0, so that the parts' images summed are the whole frame (several processes).
  int tile_part = 0, tile_parts = 1;
  // Keeps every shaded sample with its nearness (film.h), for compositing with other processes'
  // frames of other objects; the image is rendered as always.
  SampleFilm* samples = nullptr;
};

struct Frame {
  Image image;
  double build_seconds = 0;  // the core: the ray-cast core's BVH, the reference's tessellations
  // The framebuffer and each thread's scratch allocated and first touched, OpenMP's threads
  // started: outside the timed frame, so that a still's frame is a steady-state one.
  double setup_seconds = 0;
  // The frame alone: every sample traced or rasterized, and shaded. With repeat = N > 1, the
  // median of frames 2…N, and render_min their minimum; render_first is frame 1, the warm-up.
  double render_seconds = 0, render_min_seconds = 0, render_first_seconds = 0;
  int frames = 1;
  std::vector<std::uint32_t> prims;  // with record_prims: W·H·spp, image_sample_index order
  int threads = 1;
};

Frame render_frame(const PreparedScene& ps, const FrameOptions& options);
// The frame times of N frames, in order: frame 1 is the warm-up (render_first); render and
// render_min are the median and minimum of frames 2…N (of frame 1 alone when N = 1).
void set_frame_times(Frame& frame, std::vector<double> times);

// What a frame of `scene` will hold at its peak, estimated before anything is prepared: the
// geometry (the scene's meshes and the prepared copy), the core's own (Embree's BVH, ~120 bytes a
// triangle; the scanline core's projected vertices and at least one bin entry a triangle), the
// framebuffer and the encoded file, each thread's tile of samples, and with `record_prims` the
// triangle every sample saw. `cores` frames are kept at once (compare: 2).
struct FrameMemory {
  std::uint64_t geometry = 0, core = 0, textures = 0, image = 0, samples = 0, prims = 0;
  std::uint64_t total() const { return geometry + core + textures + image + samples + prims; }
  std::string describe() const;  // "1.2 GiB (geometry …, BVH …, image …, samples …)"
};
FrameMemory estimate_frame_memory(const Scene& scene, Core core, bool record_prims = false,
                                  int cores = 1);
// What the estimate counts of a scene's meshes: triangles, vertices (positions and normals) and
// the bytes its textures keep.
struct SceneSize {
  std::uint64_t triangles = 0, vertices = 0, texture_bytes = 0;
};
SceneSize scene_size(const Scene& scene);
// The same for meshes of `size` (a sweep's tessellation, before it is made).
FrameMemory estimate_frame_memory(const Scene& scene, const SceneSize& size, Core core,
                                  bool record_prims, int cores = 1);

// Throws RunError (exit 3) naming the estimate when it exceeds available_memory().
void check_frame_memory(const FrameMemory& estimate);

// The core `options` names, built over `ps` (the reference also needs options.scene). Throws
// RunError (Embree) or InputError (a scene the reference cannot render).
std::unique_ptr<TileKernel> make_kernel(const PreparedScene& ps, const FrameOptions& options);

// Frames of one prepared scene by one core: the core (its BVH, its bins) and the framebuffers
// are kept from frame to frame, and made before the first frame (build_seconds, setup_seconds).
// With `warm_up`, a first frame is rendered untimed, as the benchmarks do, so that later frames
// are the steady state.
// Where a frame's time went, in seconds: the core's per-frame preparation (wall time: the
// scanline core's projection and binning; nothing for the ray-cast core), then the tiles'
// stages as thread-seconds summed over the threads and divided by their number — comparable to
// wall time, and summing with `prepare` to about the frame's.
struct FrameStages {
  double prepare = 0, trace = 0, shade = 0, resolve = 0;
};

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
  TileKernel& kernel() { return *kernel_; }
  // Renders only the tiles of index i with i % parts == part (the rest of the image is 0).
  void share_tiles(int part, int parts) { tile_part_ = part, tile_parts_ = parts; }
  // Keeps every shaded sample of the frames from now on in `film` (null: none).
  void keep_samples(SampleFilm* film) { film_ = film; }
  int threads() const { return threads_; }
  const Image& image() const { return buffers_.image; }
  Image take_image() { return std::move(buffers_.image); }
  // Times each stage of every tile from now on (two clock reads a stage a tile, ~1 % of a
  // frame), into stages(): the last frame's.
  void time_stages(bool on) { time_stages_ = on; }
  const FrameStages& stages() const { return stages_; }

 private:
  void setup(bool warm_up);
  void prepare_buffers();  // FrameBuffers::prepare for ps_'s camera and samples

  const PreparedScene& ps_;
  std::shared_ptr<TileKernel> kernel_;
  int threads_;
  double build_seconds_ = 0, setup_seconds_ = 0;
  FrameBuffers buffers_;
  bool time_stages_ = false;
  FrameStages stages_;
  int tile_part_ = 0, tile_parts_ = 1;
  SampleFilm* film_ = nullptr;
};

}  // namespace shadelab
