// The reference core: the true surfaces of the analytic shapes, against which the two cores'
// error is measured. Spheres, planes and cubes are intersected in closed form; tori, the
// teapot's Bézier patches and curves' tubes are found on a fine tessellation (Embree) and then
// polished onto the true surface by Newton's method — along the ray for the torus's quartic, in
// (u, v, t) for a patch, in (u, t) for a tube (the point on the circle normal to the curve at u). Its hits carry the exact point and normal, which the shading core shades.
// Scenes with meshes or terrain are refused: they have no true surface to hold the cores to.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "shadelab/prepare.h"
#include "shadelab/scene.h"
#include "tile/kernel.h"

namespace shadelab {

struct ReferenceHit {
  double t = 0;            // view depth (the ray's direction has dot(d, forward) = 1)
  glm::dvec3 position{0};  // camera-relative
  glm::dvec3 normal{0};    // the exact surface normal, unit, on the side it was hit from
  int object = -1;
  int newton_iterations = 0;  // spent polishing (torus, teapot)
  double residual = 0;  // object-space distance to the true surface: |S(u,v) − p|, |f|/|∇f|
};

// The triangles of the fine tessellations the reference core would build for `scene` (its
// tori, teapots and curves), and the most it builds: a curve costs 65,536 a span.
std::uint64_t reference_triangles(const Scene& scene);
inline constexpr std::uint64_t kMaxReferenceTriangles = std::uint64_t(8) << 20;
// Throws InputError, located at the object, for a scene the reference core cannot render: an
// object without a true surface (a mesh, terrain), or fine tessellations of more than
// kMaxReferenceTriangles together. Called before anything is prepared, and by the core.
void check_reference_scene(const Scene& scene);

class ReferenceCore final : public TileKernel {
 public:
  // The fine tessellations the polished shapes are first found on.
  static constexpr int kTorusSegments = 1024, kTorusSides = 512, kTeapotTessellation = 48;
  static constexpr int kCurveSegments = 128, kCurveSides = 256;  // a span; around
  static constexpr int kTileSize = 16;

  // `ps` gives the camera, the lights, the materials and the samples per pixel (prepare(scene)
  // in any mode). Its Embree device builds with `threads` threads (0: all). Throws InputError
  // naming the first object without a true surface.
  ReferenceCore(const Scene& scene, const PreparedScene& ps, int threads = 0);
  ~ReferenceCore() override;

  // The nearest hit along camera-relative direction d from the eye beyond the near plane.
  bool intersect(const glm::dvec3& d, ReferenceHit& hit) const;
  // The nearest hit along origin + t·d (camera-relative) with t in [t_min, t_max).
  bool intersect(const glm::dvec3& origin, const glm::dvec3& d, double t_min, double t_max,
                 ReferenceHit& hit) const;

  int tile_size() const override { return kTileSize; }
  bool surface_hits() const override { return true; }
  // Surface hits: prim is the object hit, depth its view depth, point and normal exact (in
  // double, then rounded to float), the object's material.
  void trace_tile(const Tile& tile, TileHits& hits) const override;
  void shadow_tile(const Tile& tile, TileHits& hits) const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shadelab
