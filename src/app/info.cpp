#include "app/info.h"

#include <fmt/format.h>

#include "base/memory.h"

namespace shadelab::app {

namespace {

// Which normals an object's vertices get, as `info` says it, and why (normals = "auto",
// --normals).
std::string describe_normals(const Object& o) {
  const std::string why = o.normals_why.empty() ? "" : " (" + o.normals_why + ")";
  const std::string crease =
      o.crease_deg < 180.0 ? fmt::format(", crease {}°", o.crease_deg) : std::string();
  switch (o.normals) {
    case NormalSource::File:
      return "from the file" + why;
    case NormalSource::Exact:
      return "exact (the shape's)";
    case NormalSource::Area:
      return "averaged by area" + crease + why;
    case NormalSource::Angle:
      return "averaged by angle" + crease + why;
    default:
      return "averaged (the notes' rule)" + crease + why;
  }
}

// The file's materials and textures an object renders with, as `info` says it.
std::string describe_materials(const Object& o) {
  if (o.ground)
    return fmt::format("; albedo {}, fading into the background from {} to {} of its half-width",
                       kGroundAlbedo, kGroundFadeFrom, kGroundFadeTo);
  if (o.material >= 0 || o.mesh.materials.empty()) return "";
  std::size_t textured = 0;
  for (const auto& t : o.mesh.textures) textured += bool(t);
  return fmt::format("; {} material{} from the file{}", o.mesh.materials.size(),
                     o.mesh.materials.size() == 1 ? "" : "s",
                     textured ? fmt::format(", {} textured", textured) : std::string());
}

}  // namespace

SceneInfo describe(const SceneFile& file) {
  const Scene& scene = file.scene;
  SceneInfo info;
  std::size_t degenerate = 0;
  for (const Object& o : scene.objects) {
    ObjectInfo oi;
    oi.label = o.label;
    oi.triangles = o.mesh.triangle_count();
    oi.vertices = o.mesh.positions.size();
    oi.degenerate = o.mesh.degenerate;
    oi.bounds = world_bounds(o);
    oi.normals = describe_normals(o);
    oi.materials = describe_materials(o);
    info.bounds.add(oi.bounds);
    degenerate += o.mesh.degenerate;
    info.objects.push_back(std::move(oi));
  }
  info.memory = estimate_frame_memory(scene, file.render, file.render.core);
  info.available = available_memory();
  info.warnings = scene.warnings;
  if (degenerate)
    info.warnings.push_back(fmt::format("{} degenerate triangles skipped", degenerate));
  return info;
}

}  // namespace shadelab::app
