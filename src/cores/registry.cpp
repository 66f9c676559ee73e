#include "cores/registry.h"

#include <algorithm>

#include "cores/embree_isa.h"
#include "cores/raycast.h"
#include "cores/reference.h"
#include "cores/scanline.h"
#include "shadelab/error.h"
#include "shadelab/names.h"

namespace shadelab {

namespace {

void accepts_any(const Scene&) {}

std::unique_ptr<TileKernel> make_raycast(const PreparedScene& ps, const CoreOptions& o) {
  return std::make_unique<RaycastCore>(ps, o.threads, o.bvh, o.rays, o.progress, o.movable);
}
std::unique_ptr<TileKernel> make_scanline(const PreparedScene& ps, const CoreOptions& o) {
  return std::make_unique<ScanlineCore>(ps, ScanlineOptions{o.interp == Interp::Screen});
}
std::unique_ptr<TileKernel> make_reference(const PreparedScene& ps, const CoreOptions& o) {
  if (!o.scene) throw RunError("the reference core needs the scene");
  return std::make_unique<ReferenceCore>(*o.scene, ps, o.threads);
}

// Embree's BVH, ~120 bytes a triangle.
std::uint64_t raycast_bytes(const Scene&, const CoreSize& z) {
  return 120 * z.triangles;
}
// The projected vertices and at least one bin entry a triangle (its shadow maps are counted
// apart: scene_shadow_map_bytes).
std::uint64_t scanline_bytes(const Scene&, const CoreSize& z) {
  return 40 * z.vertices + 4 * z.triangles;
}
// The fine tessellations: positions, triangles, each corner's curve parameter and Embree's BVH
// over them, ~150 bytes a triangle.
std::uint64_t reference_bytes(const Scene& scene, const CoreSize&) {
  return 150 * reference_triangles(scene);
}

// A table, a row a core.
// clang-format off
const CoreRow kRows[] = {
    // core           reads  triangles maps   bvh    screen
    {Core::Raycast,   false, true,     false, true,  false, accepts_any, raycast_bytes,
     make_raycast},
    {Core::Scanline,  false, true,     true,  false, true,  accepts_any, scanline_bytes,
     make_scanline},
    {Core::Reference, true,  false,    false, false, false, check_reference_scene,
     reference_bytes, make_reference},
};
// clang-format on

}  // namespace

const CoreRow& core_row(Core core) {
  for (const CoreRow& row : kRows)
    if (row.core == core) return row;
  throw RunError("unknown core");
}

std::unique_ptr<TileKernel> make_kernel(Core core, const PreparedScene& ps,
                                        const CoreOptions& options) {
  return core_row(core).make(ps, options);
}

std::vector<const CoreRow*> core_rows() {
  std::vector<const CoreRow*> rows;
  for (const CoreRow& row : kRows) rows.push_back(&row);
  return rows;
}

std::vector<std::string> triangle_core_names() {
  std::vector<std::string> names;
  for (const CoreRow* row : core_rows())
    if (row->sees_triangles) names.push_back(name_of(row->core));
  return names;
}

std::string kernels_summary() {
  return embree_summary();
}

std::uint64_t shadow_map_bytes(std::uint64_t faces, int size) {
  return faces * std::uint64_t(size) * std::uint64_t(size) * sizeof(float);
}

// A float a texel, six faces round a point light, one for a directional light; and the
// projected pieces binned to a face (~80 bytes a triangle).
std::uint64_t scene_shadow_map_bytes(const Scene& scene, int shadow_map, std::uint64_t triangles) {
  std::uint64_t faces = 0;
  for (const LightDesc& l : scene.lights)
    if (l.shadows) faces += std::uint64_t(shadow_map_faces(l.directional));
  return faces ? shadow_map_bytes(faces, shadow_map) + 80 * triangles : 0;
}

}  // namespace shadelab
