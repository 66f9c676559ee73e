// What a render measured, and its JSON form (`--stats FILE.json`).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace shadelab {

struct Timings {
  double load = 0, prepare = 0, build = 0, setup = 0, render = 0, write = 0, total = 0;  // seconds
  double render_min = 0, render_first = 0;  // with --repeat (Frame); else = render
};

struct RenderStats {
  std::string scene, core, shading, specular;
  int width = 0, height = 0, spp = 1, threads = 1;
  std::size_t triangles = 0, objects = 0, lights = 0;
  Timings seconds;
  int frames = 1;  // --repeat
  // Samples traced and shaded per second of `render` (the frame alone).
  double samples_per_second() const;
};

// The stats as JSON (nlohmann-json, every JSON shadelab writes): the keys in the order the
// docs/cli.md lists them.
nlohmann::ordered_json stats_json(const RenderStats& s);

// The median of v (the mean of the middle two for an even count); v must not be empty.
double median(std::vector<double> v);

}  // namespace shadelab
