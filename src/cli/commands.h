// The subcommands of the `shadelab` program. Each returns its exit code or throws InputError
// (exit 2) / RunError (exit 3); main() turns exceptions into one-line messages.
#pragma once

#include <optional>

#include <string>
#include <vector>

#include "base/stats.h"
#include "shadelab/image.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"

namespace shadelab::cli {

// Flags that override the scene's [render] and [image] tables.
struct SceneOverrides {
  std::optional<std::string> core, shading, specular, interp, bvh_quality;
  std::optional<int> width, height, spp, threads;
  // The view of a fitted camera (a model file, [camera] fit = true), and the background.
  std::optional<double> azimuth, elevation;
  std::optional<std::string> up;  // +y -y +z -z +x -x
  std::optional<std::vector<double>> background;
  bool strict = false;  // a warning (a missing texture or material library) is an error
  // Shadows: every light casts (a model file's rig: its key light), a ground under a fitted
  // camera's objects, and the scanline core's map size.
  bool shadows = false, ground = false;
  std::optional<int> shadow_map;
};

// Throws InputError, worded as the CLI's flag would be refused, for any override a flag would
// refuse (rules.h): the Python module's keywords reach the commands through these.
void check(const SceneOverrides& o);

// The overrides applied to `scene`, which is then framed at its final size (frame_scene).
// Throws InputError for a view option on a camera that is not fitted.
void apply(const SceneOverrides& o, Scene& scene);

// A still of `scene` (its overrides applied) in this one process, made as `render` makes it:
// checked against the memory, prepared for its core, rendered `repeat` times (the first a
// warm-up). `stats` gets the frame's figures but load and write. For the Python module, whose
// arrays are then the pixels `render -o still.exr` writes.
Frame render_scene(Scene& scene, int repeat, RenderStats& stats);

struct RenderArgs {
  std::string scene;  // empty: the built-in default scene
  std::string output = "out.png";
  SceneOverrides overrides;
  bool quiet = false;
  std::string stats;  // JSON file, or empty
  int repeat = 1;     // frames: the first a warm-up, the median of the rest reported
  int png_compression = WriteOptions::kDefaultPngCompression;
  std::string frames;                // "a:b" or "a" of an animated scene; empty: all of them
  std::string bvh_update = "rebuild";  // a sequence's ray-cast BVH from frame to frame, or refit
  std::string distribute = "tiles";    // under mpirun: a still's tiles, or its objects
};

struct CompareArgs {
  std::string scene;
  const Scene* loaded = nullptr;  // the scene itself, instead of reading `scene` (the Python module)
  std::string a = "raycast", b = "scanline";
  SceneOverrides overrides;
  std::string output;          // difference image, or empty
  double fail = 1.0 / 255.0;   // a pixel whose error exceeds this is "off"
  double fail_percent = 0.01;  // the comparison fails when more than this % of pixels are off
  bool quiet = false;
  std::string stats;
  std::optional<int> frame;  // of an animated scene (default 0)
  // The error the heat map shows as white; default the larger of the largest error and --fail.
  std::optional<double> diff_scale;
  int repeat = 1;  // frames per core, as render's --repeat: the median of frames 2…N is timed
};

struct SweepArgs {
  std::string scene;
  const Scene* loaded = nullptr;  // the scene itself, instead of reading `scene` (the Python module)
  std::vector<int> tessellations = {4, 8, 16, 32, 64};  // at most kMaxSweepRuns combinations
  std::vector<std::string> shadings = {"flat", "gouraud", "phong"};
  std::vector<std::string> cores = {"raycast", "scanline"};
  std::vector<int> spps = {1, 4};
  std::vector<std::string> interps = {"perspective"};
  std::vector<int> shadow_maps;  // the scanline core's map sizes; empty: the scene's
  int reference_spp = 64;
  int repeat = 5;
  std::string output = "sweep";
  std::optional<int> width, height, threads;
  bool quiet = false;
  std::optional<int> frame;  // of an animated scene (default 0)
};

// The most runs (combinations) a sweep may have.
inline constexpr std::size_t kMaxSweepRuns = 1000;

// Each of the scene's warnings on stderr, "shadelab: warning: …", a line each (rank 0 alone).
void print_warnings(const Scene& scene);

int run_render(const RenderArgs& args);
int run_sweep(const SweepArgs& args);
int run_compare(const CompareArgs& args);
struct InfoArgs {
  std::string scene;  // empty: the built-in default scene
  SceneOverrides overrides;  // the image size and the view: the camera info prints
};
int run_info(const InfoArgs& args);

}  // namespace shadelab::cli
