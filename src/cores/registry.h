// The cores, one row each: its name, whether it keeps the scene after prepare, whether its hits
// are triangles, what it refuses, what it costs in memory, and how it is made. The one place
// outside a core's own files that knows the concrete cores: the frame loop makes them through
// make_kernel, and the layers above ask the rows.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "shadelab/options.h"
#include "shadelab/prepare.h"
#include "shadelab/scene.h"
#include "tile/kernel.h"

namespace shadelab {

// What a core is built with, beyond the prepared scene.
struct CoreOptions {
  int threads = 0;                      // 0: all cores
  Interp interp = Interp::Perspective;  // the scanline core's interpolation
  BvhQuality bvh = BvhQuality::Auto;    // the ray-cast core's BVH
  double rays = 0;                      // the rays it will trace (weighs its build against them)
  bool progress = false;                // the build's progress bar
  bool movable = false;                 // positions can be moved in place (TileKernel::movable)
  const Scene* scene = nullptr;         // the true surfaces, for a core that reads the scene
};

// A core's own memory, estimated before anything is prepared.
struct CoreSize {
  std::uint64_t triangles = 0, vertices = 0;
};

struct CoreRow {
  Core core;
  // It reads the scene itself after prepare (the reference core's true surfaces); the others
  // render from the prepared scene alone, so its object-space meshes can go (prepare_for).
  bool reads_scene;
  // Its hits are triangles of the prepared scene (what compare's visibility compares).
  bool sees_triangles;
  // It shadows from shadow maps (the scanline core), not occlusion rays.
  bool shadow_maps;
  // It builds a BVH over the triangles, which a sequence rebuilds or refits frame to frame (the
  // ray-cast core; render --bvh-update).
  bool bvh;
  // It can interpolate attributes linearly in screen space (Interp::Screen: the scanline core).
  bool screen_interp;
  // Throws InputError, located in the scene, for a scene the core cannot render; before
  // anything is prepared.
  void (*check)(const Scene& scene);
  // The bytes of its own structures for meshes of `size` (BVH, bins, fine tessellations; the
  // shadow maps apart).
  std::uint64_t (*bytes)(const Scene& scene, const CoreSize& size);
  std::unique_ptr<TileKernel> (*make)(const PreparedScene& ps, const CoreOptions& options);
};

const CoreRow& core_row(Core core);
// Every core's row, in the enumeration's order.
std::vector<const CoreRow*> core_rows();

// The core `core` over `ps`. Throws RunError (Embree) or InputError (a scene the reference core
// cannot render).
std::unique_ptr<TileKernel> make_kernel(Core core, const PreparedScene& ps,
                                        const CoreOptions& options);

// The names of the cores whose hits are triangles, in the enumeration's order: what a sweep's
// tessellation changes (sweep --core).
std::vector<std::string> triangle_core_names();

// What the cores run on this CPU, for --version: "Embree 3.13.5, avx2 kernels (CPU: AMD EPYC,
// up to avx2)" (embree_isa.h).
std::string kernels_summary();

// The bytes the shadow maps of `faces` faces take at `size` texels a side, and those of a
// scene's shadowing lights: the scanline core's maps, counted by one formula.
std::uint64_t shadow_map_bytes(std::uint64_t faces, int size);
std::uint64_t scene_shadow_map_bytes(const Scene& scene, int shadow_map, std::uint64_t triangles);

}  // namespace shadelab
