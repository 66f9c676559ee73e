// The reference core: the true surfaces of the analytic shapes, against which the two cores'
// error is measured. Spheres, planes and cubes are intersected in closed form; tori and the
// teapot's Bézier patches are found on a fine tessellation (Embree) and then polished onto the
// true surface by Newton's method — along the ray for the torus's quartic, in (u, v, t) for a
// patch. Every hit is shaded with its exact surface normal by the shading core's illuminate().
// Scenes with meshes or terrain are refused: they have no true surface to hold the cores to.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "shadelab/image.h"
#include "shadelab/progress.h"
#include "shadelab/scene.h"
#include "shadelab/shading.h"

namespace shadelab {

struct ReferenceHit {
  double t = 0;            // view depth (the ray's direction has dot(d, forward) = 1)
  glm::dvec3 position{0};  // camera-relative
  glm::dvec3 normal{0};    // the exact surface normal, unit, on the side it was hit from
  int object = -1;
  int newton_iterations = 0;  // spent polishing (torus, teapot)
  double residual = 0;  // object-space distance to the true surface: |S(u,v) − p|, |f|/|∇f|
};

class ReferenceCore {
 public:
  // The fine tessellations the polished shapes are first found on.
  static constexpr int kTorusSegments = 1024, kTorusSides = 512, kTeapotTessellation = 48;

  // `ps` gives the camera, the lights and the materials (prepare(scene) in any mode). Throws
  // InputError naming the first object without a true surface.
  ReferenceCore(const Scene& scene, const PreparedScene& ps);
  ~ReferenceCore();

  // The nearest hit along camera-relative direction d from the eye beyond the near plane.
  bool intersect(const glm::dvec3& d, ReferenceHit& hit) const;
  // The frame at `spp` = k² stratified samples per pixel, as the cores place them. With
  // `objects`, also gives each pixel the object all its samples hit (−1: none, or several).
  Image render(int spp, int threads, Progress& progress, std::vector<int>* objects = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shadelab
