// The subcommands of the `shadelab` program: each reads its scene, runs the application layer
// (src/app/), writes its files and prints its report. Each returns its exit code or throws
// InputError (exit 2) / RunError (exit 3); main() turns exceptions into one-line messages.
#pragma once

#include <optional>

#include <string>
#include <vector>

#include "app/compare.h"
#include "app/overrides.h"
#include "app/sweep.h"
#include "shadelab/image.h"
#include "shadelab/scene.h"

namespace shadelab::cli {

using app::SceneOverrides;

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
  SceneOverrides overrides;
  app::CompareOptions options;
  std::string output;  // the heat map, or empty
  bool quiet = false;
  std::string stats;
  std::optional<int> frame;  // of an animated scene (default 0)
};

struct SweepArgs {
  std::string scene;
  app::SweepOptions options;
  std::string output = "sweep";
  bool quiet = false;
};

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
