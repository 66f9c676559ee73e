// info: what a scene holds, as `shadelab info` prints it — each object's triangles, bounds,
// normals and materials, the whole scene's bounds, the frame's memory and the warnings.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "shadelab/render.h"
#include "shadelab/scene.h"

namespace shadelab::app {

struct ObjectInfo {
  std::string label;
  std::size_t triangles = 0, vertices = 0, degenerate = 0;
  WorldBounds bounds;
  std::string normals;    // which normals its vertices get: "averaged by angle", …
  std::string materials;  // the file's materials and textures it renders with ("" for none)
};

struct SceneInfo {
  std::vector<ObjectInfo> objects;
  WorldBounds bounds;           // every object's
  FrameMemory memory;           // a frame's estimate with the scene's core
  std::uint64_t available = 0;  // bytes of memory available
  // The scene's warnings, and the degenerate triangles skipped.
  std::vector<std::string> warnings;
};

// A scene file's scene, and a frame's memory under its render options.
SceneInfo describe(const SceneFile& file);

}  // namespace shadelab::app
