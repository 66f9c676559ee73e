// A still of a scene, and a sequence of an animated scene's frames: what `render` does between
// reading the scene and writing its files, the same for the CLI and the Python module. Under
// mpirun the ranks share the work (ranks.h); alone, every call is one process's.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "app/overrides.h"
#include "base/stats.h"
#include "scene/animation.h"
#include "shadelab/image.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"

namespace shadelab::app {

// --distribute objects: the scene is read once without geometry, to weigh its objects by their
// triangles, then again with this rank's share loaded; the other ranks' objects are dropped.
// `path` empty: the built-in default scene.
SceneFile load_share(const std::string& path, bool sequence, bool shadows, const WarningSink& warn);

// The core the scene names, able to render it (its registry row's validation, cores/registry.h):
// throws InputError for a scene the core cannot render.
void check_core(const Scene& scene, Core core);

// The frame options a scene file's render options give `core`.
FrameOptions frame_options(const SceneFile& file, Core core);
// The stats of one core's frame of `file` (prepared as `ps`): all but load, write and total.
RenderStats frame_stats(const SceneFile& file, const PreparedScene& ps, Core core, const Frame& f);

struct StillOptions {
  int repeat = 1;           // frames: the first a warm-up, the median of the rest reported
  bool progress = false;    // a progress bar on stderr (rank 0's)
  ProgressWatch watch;      // told the frames' progress, if set (rank 0's)
  bool by_objects = false;  // under mpirun, the ranks share the objects, not the tiles
};

// Each rank's host, triangles and peak memory, on rank 0.
struct RankReport {
  std::vector<std::string> hosts;
  std::vector<double> triangles, peak_bytes;
};

struct Still {
  Frame frame;         // on rank 0, the whole image
  RenderStats stats;   // but load, write and total
  FrameMemory memory;  // the frame's estimate (this rank's)
  RankReport ranks;    // with several ranks
  bool by_objects = false;
};

// A still of `file` (its overrides applied) with its render options: checked against the memory,
// prepared for its core, rendered `repeat` times. Under mpirun every rank returns; rank 0's holds
// the image. The triangle cores render from the prepared scene alone: the object-space meshes are
// released as they are prepared (prepare_for).
Still render_still(SceneFile& file, const StillOptions& options);

// The stats JSON `render --stats` writes of a still: the frame's, its memory beside the
// process's measured peak, and each rank's with several.
std::string still_json(const Still& still);

// The process's peak resident memory (VmHWM).
double peak_memory_bytes();

// One frame of a sequence: which rank rendered it, and where its time went.
struct FrameTimes {
  int frame = 0, rank = 0;
  double prepare = 0, build = 0, render = 0, write = 0;
  bool refitted = false;
};

struct Sequence {
  FrameRange range;
  std::vector<FrameTimes> times;  // every rank's, on rank 0
  std::size_t triangles = 0;      // the last frame's
  // As the stats and the report name them: the core, the shading, and what became of the BVH
  // between frames as asked — "refit", "rebuild", or "none" for a core without one.
  std::string core, shading, bvh_update;
};

// Where each frame of a sequence goes as soon as it is rendered (the CLI writes its file).
using FrameSink = std::function<void(int frame, const Image& image)>;

// The frames `range` of an animated scene, each handed to `sink` as soon as it is rendered. The
// ray-cast core builds its BVH again each frame, or with `refit` refits it while the triangles
// stay the same; the scanline core bins every frame anyway. Under mpirun each rank takes the
// next frame from a counter on rank 0 until none is left; rank 0's progress bar counts its own.
Sequence render_sequence(const SceneFile& file, const FrameRange& range, bool refit, bool progress,
                         const FrameSink& sink);

// The stats JSON `render --stats` writes of a sequence.
std::string sequence_json(const SceneFile& file, const Sequence& seq, double load_seconds,
                          double total_seconds);

}  // namespace shadelab::app
