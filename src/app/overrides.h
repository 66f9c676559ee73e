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
  // The view of a fitted camera (a model file, [camera] fit = true), and the background: R, G
  // and B in sRGB, each 0 to 1 (as a colour picker gives them; the scene's own is linear).
  std::optional<double> azimuth, elevation;
  std::optional<std::string> up;  // +y -y +z -z +x -x
  std::optional<std::vector<double>> background;
  bool strict = false;  // a warning (a missing texture or material library) is an error
  // Shadows: every light casts (a model file's rig: its key light), a ground under a fitted
  // camera's objects, and the scanline core's map size.
  bool shadows = false, ground = false;
  std::optional<int> shadow_map;
  // The normals of every object whose mesh is not an analytic shape's (a model file's one
  // object): average, area, angle, file or auto (normal_names), and the crease angle in degrees
  // (0 to 180) within which faces are smoothed together.
  std::optional<std::string> normals;
  std::optional<double> crease;
};

// --normals' values.
const std::vector<std::string>& normal_names();

// Throws InputError, worded as the CLI's flag would be refused, for any override a flag would
// refuse (rules.h): the Python module's keywords reach the commands through these.
void check(const SceneOverrides& o);

// --background's text, "R,G,B", as its numbers (NaN for one that is not a number), and the
// check its flag and keyword share: three numbers, each from 0 to 1 (sRGB). Throws InputError
// "--background: …".
std::vector<double> parse_background(const std::string& text);
// `given`: the text as the user wrote it, for the message (empty: the numbers).
void check_background(const std::vector<double>& rgb, std::string given = "");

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
