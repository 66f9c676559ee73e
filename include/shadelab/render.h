// One frame of a prepared scene with a chosen core (render_frame), and what it will cost in
// memory before it is made. The frame loop itself, kept from frame to frame, is FrameRenderer
// (src/frame/frame_renderer.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "shadelab/image.h"
#include "shadelab/prepare.h"
#include "shadelab/scene.h"

namespace shadelab {

struct SampleFilm;  // src/frame/film.h

// What several processes ask of one frame (render --distribute); a frame alone leaves it be.
struct FrameShare {
  // This process renders the tiles whose index i has i % parts == part and leaves the others'
  // pixels 0, so that the parts' images summed are the whole frame.
  int part = 0, parts = 1;
  // Keeps every shaded sample with its nearness (src/frame/film.h), for compositing with other
  // processes' frames of other objects; the image is rendered as always.
  SampleFilm* film = nullptr;
};

// How a frame is made, set by name:
//   render_frame(ps, FrameOptions().with_core(Core::Scanline).with_threads(1))
struct FrameOptions {
  Core core = Core::Raycast;
  Interp interp = Interp::Perspective;  // scanline only
  int threads = 0;                      // 0: all cores
  bool progress = false;                // a progress bar on stderr (if it is a terminal)
  ProgressWatch watch;                  // told the frame's progress (base/progress.h), if set
  bool keep_prims = false;              // Frame::prims: the triangle each sample saw
  bool keep_shadows = false;            // Frame::shadows: each sample's visibility of each light
  const Scene* scene = nullptr;         // the reference core needs the true surfaces
  int repeat = 1;                       // frames rendered: the first a warm-up (Frame)
  // The frames the core will render, for a core that weighs its build against them (the
  // ray-cast core's BVH quality and compaction); 0: `repeat`. A benchmark's steady state: many.
  double expected_frames = 0;
  BvhQuality bvh = BvhQuality::Auto;    // ray-cast only
  // A core whose geometry can be moved from frame to frame (TileKernel::movable, update_positions): for the
  // ray-cast core, a BVH that can be refitted.
  bool movable = false;
  FrameShare share;

  FrameOptions() {}  // not an aggregate: never filled by position
  FrameOptions& with_core(Core c) { return core = c, *this; }
  FrameOptions& with_interp(Interp i) { return interp = i, *this; }
  FrameOptions& with_threads(int n) { return threads = n, *this; }
  FrameOptions& with_progress(bool on) { return progress = on, *this; }
  FrameOptions& with_watch(ProgressWatch w) { return watch = std::move(w), *this; }
  FrameOptions& with_prims(bool on) { return keep_prims = on, *this; }
  FrameOptions& with_shadows(bool on) { return keep_shadows = on, *this; }
  FrameOptions& with_scene(const Scene* s) { return scene = s, *this; }
  FrameOptions& with_repeat(int n) { return repeat = n, *this; }
  FrameOptions& with_expected_frames(double n) { return expected_frames = n, *this; }
  FrameOptions& with_bvh(BvhQuality q) { return bvh = q, *this; }
  FrameOptions& with_movable(bool on) { return movable = on, *this; }
  FrameOptions& with_share(const FrameShare& s) { return share = s, *this; }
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
  std::vector<std::uint32_t> prims;  // with keep_prims: W·H·spp, image_sample_index order
  // With keep_shadows and lights that cast shadows: per shadowing light (Light::shadow_index),
  // W·H·spp visibilities in image_sample_index order, light after light; −1 where the sample
  // hit nothing.
  std::vector<float> shadows;
  int threads = 1;
};

Frame render_frame(const PreparedScene& ps, const FrameOptions& options);

// The scene prepared for `core` under `options`: prepare_and_release (the object-space meshes
// freed as each object is prepared) unless the core reads the scene (the reference core's true
// surfaces).
PreparedScene prepare_for(Core core, Scene& scene, const RenderOptions& options);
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
  std::uint64_t shadow_maps = 0;  // the scanline core's, for lights that cast shadows
  std::uint64_t total() const {
    return geometry + core + textures + image + samples + prims + shadow_maps;
  }
  std::string describe() const;  // "1.2 GiB (geometry …, BVH …, image …, samples …)"
};
FrameMemory estimate_frame_memory(const Scene& scene, const RenderOptions& options, Core core,
                                  bool record_prims = false, int cores = 1);
// What the estimate counts of a scene's meshes: triangles, vertices (positions and normals) and
// the bytes its textures keep.
struct SceneSize {
  std::uint64_t triangles = 0, vertices = 0, texture_bytes = 0;
};
SceneSize scene_size(const Scene& scene);
// The same for meshes of `size` (a sweep's tessellation, before it is made).
FrameMemory estimate_frame_memory(const Scene& scene, const RenderOptions& options,
                                  const SceneSize& size, Core core, bool record_prims,
                                  int cores = 1);

// Throws RunError (exit 3) naming the estimate when it exceeds available_memory().
void check_frame_memory(const FrameMemory& estimate);

}  // namespace shadelab
