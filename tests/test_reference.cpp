// The reference core's own accuracy: hits on the true surfaces, exact normals, convergence.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>

#include <fmt/format.h>

#include "cores/reference.h"
#include "shadelab/error.h"
#include "shadelab/transform.h"
#include "util.h"

namespace shadelab {
namespace {

SceneFile analytic_scene(const std::string& objects) {
  return test::scene_from_toml(R"(
[camera]
eye = [0.4, 1.6, 4.5]
look_at = [0, 0.3, 0]
[image]
width = 96
height = 64
[[lights]]
position = [2, 4, 3]
)" + objects);
}

// Runs f(hit) for the hits of a grid of rays over the image.
template <class F>
int for_grid_hits(const ReferenceCore& rc, const PreparedScene& ps, F&& f) {
  int n = 0;
  for (int y = 0; y < ps.camera.height; y += 3)
    for (int x = 0; x < ps.camera.width; x += 3) {
      ReferenceHit h;
      if (rc.intersect(glm::dvec3(ps.camera.ray_direction(x + 0.5f, y + 0.5f)), h)) f(h), ++n;
    }
  return n;
}

TEST(Reference, SphereHitsAreOnTheSphereWithRadialNormals) {
  const SceneFile s = analytic_scene(
      "[[objects]]\nshape = \"sphere\"\nradius = 1.3\ntranslate = [0.2, 0.3, -0.1]\n");
  const PreparedScene ps = prepare(s);
  const ReferenceCore rc(s.scene, ps);
  const glm::dvec3 centre = glm::dvec3(0.2, 0.3, -0.1) - s.scene.camera.eye;
  const int n = for_grid_hits(rc, ps, [&](const ReferenceHit& h) {
    EXPECT_NEAR(glm::length(h.position - centre), 1.3, 1e-12);
    const glm::dvec3 radial = glm::normalize(h.position - centre);
    EXPECT_NEAR(glm::dot(h.normal, radial), 1.0, 1e-12);
  });
  EXPECT_GT(n, 200);
}

TEST(Reference, TorusHitsArePolishedOntoTheQuartic) {
  const SceneFile s = analytic_scene(
      "[[objects]]\nshape = \"torus\"\nmajor = 1.2\nminor = 0.35\nrotate = [30, 0, 0]\n");
  const PreparedScene ps = prepare(s);
  const ReferenceCore rc(s.scene, ps);
  const glm::dmat4 to_object = glm::inverse(translation(-s.scene.camera.eye) *
                                            object_to_world(s.scene.objects[0].transform));
  int polished = 0;
  const int n = for_grid_hits(rc, ps, [&](const ReferenceHit& h) {
    EXPECT_LT(h.residual, 1e-12);
    // In object space the point is `minor` from the ring of radius `major` about y, and the
    // normal points from the ring to it.
    const glm::dvec3 p(to_object * glm::dvec4(h.position, 1.0));
    const glm::dvec3 ring = 1.2 * glm::normalize(glm::dvec3(p.x, 0, p.z));
    EXPECT_NEAR(glm::length(p - ring), 0.35, 1e-11);
    const glm::dvec3 want = glm::normalize(normal_matrix(glm::inverse(to_object)) * (p - ring));
    EXPECT_NEAR(std::abs(glm::dot(h.normal, want)), 1.0, 1e-10);
    polished += h.newton_iterations > 1;
  });
  EXPECT_GT(n, 150);
  EXPECT_GT(polished, n / 2) << "the tessellated hits are moved onto the surface";
}

TEST(Reference, TeapotHitsLieOnThePatches) {
  const SceneFile s = analytic_scene("[[objects]]\nshape = \"teapot\"\nscale = 0.5\n");
  const PreparedScene ps = prepare(s);
  const ReferenceCore rc(s.scene, ps);
  const glm::dmat4 to_object = glm::inverse(translation(-s.scene.camera.eye) *
                                            object_to_world(s.scene.objects[0].transform));
  // The distance from p to the nearest patch, found here and not by the core: on each patch
  // the nearest of a 33×33 grid, then Gauss-Newton on |S(u, v) − p|² from there; the least.
  const auto distance_to_patches = [](const glm::dvec3& p) {
    double nearest = HUGE_VAL;
    for (const BezierPatch& patch : teapot_patches()) {
      double bu = 0, bv = 0, bd = HUGE_VAL;
      for (int i = 0; i <= 32; ++i)
        for (int j = 0; j <= 32; ++j) {
          const double d = glm::length(patch.eval(i / 32.0, j / 32.0) - p);
          if (d < bd) bd = d, bu = i / 32.0, bv = j / 32.0;
        }
      for (int it = 0; it < 30; ++it) {
        glm::dvec3 su, sv;
        patch.derivatives(bu, bv, su, sv);
        const glm::dvec3 r = patch.eval(bu, bv) - p;
        const double a = glm::dot(su, su), b = glm::dot(su, sv), c = glm::dot(sv, sv);
        const double det = a * c - b * b;
        if (det == 0) break;
        const double gu = glm::dot(su, r), gv = glm::dot(sv, r);
        bu = std::clamp(bu - (c * gu - b * gv) / det, 0.0, 1.0);
        bv = std::clamp(bv - (a * gv - b * gu) / det, 0.0, 1.0);
      }
      nearest = std::min(nearest, glm::length(patch.eval(bu, bv) - p));
    }
    return nearest;
  };
  double worst = 0;
  const int n = for_grid_hits(rc, ps, [&](const ReferenceHit& h) {
    const glm::dvec3 p(to_object * glm::dvec4(h.position, 1.0));
    worst = std::max(worst, distance_to_patches(p));
    EXPECT_NEAR(glm::length(h.normal), 1.0, 1e-12);
  });
  EXPECT_GT(n, 80);
  // Object-space distance to the patches after Newton: far below a float's resolution at this
  // size (the teapot is ~3 units across).
  EXPECT_LT(worst, 1e-9);
}

TEST(Reference, SixtyFourSamplesConvergeFromSixteen) {
  SceneFile s = load_scene(test::source_dir() / "scenes/teapot.toml");
  s.scene.image.width = 200;
  s.scene.image.height = 112;
  PreparedScene ps = prepare(s);
  const auto reference_at = [&](int spp) {
    ps.spp = spp;
    return render_frame(ps, FrameOptions().with_core(Core::Reference).with_scene(&s.scene)).image;
  };
  const Image a = reference_at(16), b = reference_at(64);
  const Comparison c = compare_images(a, b, 1.0 / 255.0);
  std::printf("reference 16 → 64 spp: RMSE %.3g, max %.3g\n", c.rmse, c.max_error);
  RecordProperty("rmse_16_64", std::to_string(c.rmse));
  EXPECT_LT(c.rmse, 5e-3);
  // …and the tessellated cores approach it: a fine teapot at 16 spp is closer than a coarse one.
  const auto error_at = [&](int t) {
    SceneFile fine = s;
    retessellate(fine.scene.objects[0], t);
    fine.render.spp = 16;
    const PreparedScene pf = prepare(fine);
    return compare_images(render_frame(pf, FrameOptions()).image, b, 1.0).rmse;
  };
  EXPECT_LT(error_at(24), error_at(3));
}

TEST(Reference, MeshesAndTerrainAreRefused) {
  const SceneFile s = analytic_scene("[[objects]]\nshape = \"terrain\"\n");
  EXPECT_THROW(ReferenceCore(s.scene, prepare(s)), InputError);
  const test::CliResult r =
      test::run_cli("render " + (test::source_dir() / "scenes/bunny.toml").string() +
                    " --core reference -q -o /tmp/shadelab-never-written.png");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("objects[0] (models/bunny.off): the reference core renders only shapes with "
                       "a true surface"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists("/tmp/shadelab-never-written.png"));
}

// The plane is a square of its size: a ray hits it exactly where |x| and |z| are within half the
// size (seen from straight above, in closed form).
TEST(Reference, APlaneEndsAtHalfItsSize) {
  const SceneFile s = test::scene_from_toml(
      "[camera]\neye = [0, 3, 0]\nlook_at = [0, 0, 0]\nup = [0, 0, -1]\n[image]\nwidth = 8\n"
      "height = 8\n[[objects]]\nshape = \"plane\"\nsize = 2\n");
  const PreparedScene ps = prepare(s);
  const ReferenceCore rc(s.scene, ps);
  int hits = 0, checked = 0;
  for (double x = -1.9; x < 2; x += 0.2)
    for (double z = -1.9; z < 2; z += 0.2) {
      if (std::abs(std::abs(x) - 1) < 0.05 || std::abs(std::abs(z) - 1) < 0.05) continue;
      ReferenceHit h;
      const bool hit = rc.intersect(glm::dvec3(x / 3, -1, z / 3), h);  // reaches (x, 0, z) at 3
      EXPECT_EQ(hit, std::abs(x) < 1 && std::abs(z) < 1) << x << ", " << z;
      hits += hit, ++checked;
    }
  EXPECT_GT(hits, 50);
  EXPECT_GT(checked - hits, 200);
}

}  // namespace
}  // namespace shadelab
