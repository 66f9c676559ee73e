// What a front end (the CLI's flags, the Python module's keywords) changes of a scene it has
// read, and how a scene is read: the overrides, checked by the commands' argument rules
// (rules.h), applied, and the scene framed at its final size.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "shadelab/error.h"
#include "shadelab/names.h"
#include "shadelab/scene.h"

namespace shadelab::app {

// Flags that override a scene file's render options ([render]) and its scene's [image] table.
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

// The overrides applied to `file`: its render options, and its scene, which is then framed at
// its final size (frame_scene). Throws InputError for a view option on a camera that is not
// fitted.
void apply(const SceneOverrides& o, SceneFile& file);

// Where a scene's warnings go as it is read (the CLI prints them; none: dropped).
using WarningSink = std::function<void(const std::string&)>;

// The scene a command names: the built-in default (an empty path), a model file as the scene,
// or a scene file; each of its warnings given to `warn`.
SceneFile load(const std::string& path, const WarningSink& warn);

// The scene file `read` gives, its overrides applied. --threads bounds the whole run — the
// readers that parse a file in parallel and the image writer too — and the file's own [render]
// threads once it is read (set_default_threads, base/parallel.h).
SceneFile read_and_apply(const SceneOverrides& overrides, const std::function<SceneFile()>& read);

// The enumeration value a checked name names.
template <class E>
E pick(const std::string& word) {
  if (const std::optional<E> e = from_name<E>(word)) return *e;
  throw InputError(fmt::format("unknown value '{}'", word));  // the rules have checked already
}

}  // namespace shadelab::app
