// Curves: the swept tube of a cubic B-spline or Bézier curve, tessellated for the triangle cores
// and exact for the reference core.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "cores/reference.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/shapes.h"
#include "util.h"

namespace shadelab {
namespace {

// Four equally spaced collinear points: the uniform B-spline is the segment from
// (P0 + 4P1 + P2)/6 = (0, −0.5, 0) to (P1 + 4P2 + P3)/6 = (0, 0.5, 0), its tube a cylinder.
CubicCurve straight(double radius) {
  CubicCurve c;
  for (double y : {-1.5, -0.5, 0.5, 1.5}) c.points.push_back({0.0, y, 0.0, radius});
  return c;
}

CubicCurve wavy() {
  CubicCurve c;
  const double p[6][4] = {{-2, 0, 0, 0.1},  {-1, 1.5, 0.5, 0.3}, {0, -1, 0, 0.2},
                          {1, 1.2, -0.5, 0.35}, {2, 0, 0, 0.15}, {2.5, 1, 1, 0.1}};
  for (const auto& q : p) c.points.push_back({q[0], q[1], q[2], q[3]});
  return c;
}

TEST(Curves, AStraightBSplineIsACylinderWithRadialNormals) {
  const Mesh m = make_curve(straight(0.5), 8, 16);
  EXPECT_EQ(m.positions.size(), 9u * 16u);
  EXPECT_EQ(m.triangles.size(), 2u * 8u * 16u);
  double y_min = HUGE_VAL, y_max = -HUGE_VAL;
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const glm::dvec3 p(m.positions[i]), n(m.normals[i]);
    EXPECT_NEAR(std::hypot(p.x, p.z), 0.5, 1e-6) << i;
    EXPECT_NEAR(n.x, p.x / 0.5, 1e-6);
    EXPECT_NEAR(n.y, 0.0, 1e-6);
    EXPECT_NEAR(n.z, p.z / 0.5, 1e-6);
    y_min = std::min(y_min, p.y), y_max = std::max(y_max, p.y);
  }
  EXPECT_NEAR(y_min, -0.5, 1e-6);
  EXPECT_NEAR(y_max, 0.5, 1e-6);
}

// The cylinder's front seen head-on by the reference core: N = L = V = +z at the centre pixel,
// so it is ka·Ia + kd·I + ks·I exactly.
TEST(Curves, TheCylindersCentrePixelIsTheClosedForm) {
  const SceneFile s = test::scene_from_toml(
      "ambient = [0.1, 0.1, 0.1]\n[camera]\neye = [0, 0, 5]\n[image]\nwidth = 33\nheight = 33\n"
      "[materials.m]\nka = [0.2, 0.2, 0.2]\nkd = [0.5, 0.5, 0.5]\nks = [0.25, 0.25, 0.25]\n"
      "ns = 10\n[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n[[objects]]\n"
      "shape = \"curve\"\npoints = [[0, -1.5, 0], [0, -0.5, 0], [0, 0.5, 0], [0, 1.5, 0]]\n"
      "radius = 0.5\nmaterial = \"m\"\n[render]\ncore = \"reference\"\n");
  const PreparedScene ps = prepare(s);
  FrameOptions options;
  options.core = Core::Reference;
  options.scene = &s.scene;
  const Image im = render_frame(ps, options).image;
  const glm::vec3 centre = im.pixels[16 * 33 + 16];
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(centre[c], 0.2 * 0.1 + 0.5 + 0.25, 1e-5);
}

// The same control polygon in both bases: the same curve, span by span, and the same image.
TEST(Curves, BezierAndBSplineFormsOfOneCurveAgree) {
  const CubicCurve b = wavy(), z = b.as_bezier();
  ASSERT_EQ(z.spans(), b.spans());
  for (double u = 0; u <= b.spans(); u += 0.0625) {
    glm::dvec3 c1, d1, e1, c2, d2, e2;
    double r1, s1, r2, s2;
    b.eval(u, c1, d1, e1, r1, s1);
    z.eval(u, c2, d2, e2, r2, s2);
    EXPECT_LT(glm::length(c1 - c2), 1e-12) << u;
    EXPECT_LT(glm::length(d1 - d2), 1e-11) << u;
    EXPECT_NEAR(r1, r2, 1e-12);
  }
  const auto scene = [](const CubicCurve& c) {
    std::string pts, radii;
    for (const glm::dvec4& p : c.points) {
      pts += fmt::format("{}[{:.17g}, {:.17g}, {:.17g}]", pts.empty() ? "" : ", ", p.x, p.y, p.z);
      radii += fmt::format("{}{:.17g}", radii.empty() ? "" : ", ", p.w);
    }
    return test::scene_from_toml(fmt::format(
        "[camera]\neye = [0, 1.5, 6]\n[image]\nwidth = 160\nheight = 90\n[[lights]]\n"
        "position = [-3, 4, 5]\n[[objects]]\nshape = \"curve\"\nbasis = \"{}\"\n"
        "points = [{}]\nradius = [{}]\nsegments = 16\nsides = 12\n",
        c.bezier ? "bezier" : "bspline", pts, radii));
  };
  const Image a = test::render_raycast(scene(b)), c = test::render_raycast(scene(z));
  double worst = 0;
  int lit = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    worst = std::max(worst, double(glm::length(a.pixels[i] - c.pixels[i])));
    lit += a.pixels[i] != glm::vec3(0.f);
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(lit, 500);  // the curve is in view
}

// Every reference hit lies on the true tube: independently of the core's Newton, there is a u
// (bracketed on a fine grid, then bisected) where p lies in the plane normal to the curve and
// at the distance r(u) from it.
TEST(Curves, ReferenceHitsLieOnTheTrueTube) {
  const SceneFile s = test::scene_from_toml(
      "[camera]\neye = [0, 1.5, 6]\n[image]\nwidth = 64\nheight = 36\n[[objects]]\n"
      "shape = \"curve\"\npoints = [[-2, 0, 0], [-1, 1.5, 0.5], [0, -1, 0], [1, 1.2, -0.5], "
      "[2, 0, 0], [2.5, 1, 1]]\nradius = [0.1, 0.3, 0.2, 0.35, 0.15, 0.1]\n");
  const CubicCurve curve = wavy();
  const PreparedScene ps = prepare(s);
  const ReferenceCore core(s.scene, ps);
  const CameraFrame& cam = ps.camera;
  int hits = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const double nx = 2.0 * (x + 0.5) / cam.width - 1.0, ny = 1.0 - 2.0 * (y + 0.5) / cam.height;
      const glm::dvec3 d = glm::dvec3(cam.forward) +
                           glm::dvec3(cam.right) * (nx * cam.tan_half_fov * cam.aspect) +
                           glm::dvec3(cam.up) * (ny * cam.tan_half_fov);
      ReferenceHit h;
      if (!core.intersect(d, h)) continue;
      ++hits;
      const glm::dvec3 p = h.position + s.scene.camera.eye;  // object space: no transform
      const auto plane = [&](double u) {
        glm::dvec3 c, d1, d2;
        double r, dr;
        curve.eval(u, c, d1, d2, r, dr);
        return glm::dot(p - c, d1);
      };
      double best = HUGE_VAL;
      const int steps = 4000;
      for (int k = 0; k < steps; ++k) {
        double lo = curve.spans() * double(k) / steps, hi = curve.spans() * double(k + 1) / steps;
        if ((plane(lo) > 0) == (plane(hi) > 0)) continue;
        for (int b = 0; b < 60; ++b) {
          const double mid = 0.5 * (lo + hi);
          ((plane(mid) > 0) == (plane(lo) > 0) ? lo : hi) = mid;
        }
        glm::dvec3 c, d1, d2;
        double r, dr;
        curve.eval(lo, c, d1, d2, r, dr);
        best = std::min(best, std::abs(glm::length(p - c) - r) / r);
      }
      EXPECT_LT(best, 1e-6) << "pixel " << x << ", " << y;
    }
  EXPECT_GT(hits, 100);
}

TEST(Curves, BadCurvesAreRefusedAtTheirKeys) {
  const auto error = [](const std::string& body) {
    return test::parse_error("[[objects]]\nshape = \"curve\"\n" + body);
  };
  EXPECT_EQ(error("basis = \"bezier\"\npoints = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 1, 0], "
                  "[4, 0, 0]]\n"),
            "test.toml:4:10: objects[0].points has 5 points; a Bézier curve needs 3k + 1 (4, 7, "
            "10, …)");
  EXPECT_EQ(error("points = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 1, 0]]\nradius = [0.1, 0.2]\n"),
            "test.toml:4:10: objects[0].radius has 2 radii for 4 points");
  EXPECT_EQ(error("points = [[0, 0, 0], [1, 0], [2, 0, 0], [3, 1, 0]]\n"),
            "test.toml:3:10: objects[0].points [1] must be an array of 3 finite numbers");
}

// A tube of zero radius has no surface: the reference core renders it as nothing (it crashed in
// its constructor), and so do tiny radii, through render, compare and sweep.
TEST(Curves, ZeroAndTinyRadiiRenderAsNothingInTheReference) {
  for (const char* radius : {"[0, 0, 0, 0]", "1e-300", "[0, 1e-30, 0, 0]"}) {
    SCOPED_TRACE(radius);
    const SceneFile s = test::scene_from_toml(fmt::format(
        "[camera]\neye = [0, 0, 5]\n[image]\nwidth = 32\nheight = 32\n[[lights]]\n"
        "type = \"point\"\nposition = [2, 2, 5]\n[[objects]]\nshape = \"curve\"\n"
        "points = [[-1, 0, 0], [0, 1, 0], [1, 0, 0], [2, 1, 0]]\nradius = {}\n",
        radius));
    const PreparedScene ps = prepare(s);
    const Image im =
        render_frame(ps, FrameOptions().with_core(Core::Reference).with_threads(1).with_scene(&s.scene))
            .image;
    for (const glm::vec3& p : im.pixels) ASSERT_EQ(p, s.scene.image.background);
  }
  test::TempDir dir;
  dir.write("zero.toml",
            "[[objects]]\nshape = \"curve\"\npoints = [[-1, 0, 0], [0, 1, 0], [1, 0, 0], "
            "[2, 1, 0]]\nradius = [0, 0, 0, 0]\n");
  const std::string scene = (dir / "zero.toml").string();
  EXPECT_EQ(test::run_cli(fmt::format("render {} --core reference --width 32 --height 32 -q -o {}",
                                      scene, (dir / "z.png").string()))
                .exit_code,
            0);
  EXPECT_EQ(test::run_cli(fmt::format("compare {} --a raycast --b reference --width 32 --height "
                                      "32 -q",
                                      scene))
                .exit_code,
            0);
  EXPECT_EQ(test::run_cli(fmt::format("sweep {} --tessellation 4 --shading flat --core raycast "
                                      "--spp 1 --repeat 1 --reference-spp 1 --width 32 --height "
                                      "32 -q -o {}",
                                      scene, (dir / "sweep").string()))
                .exit_code,
            0);
}

// A Bézier end whose handle is its end point has c′ = 0 there (the fuzzer's find: a tube of
// radius 5.2 round such a curve gave the reference core a NaN pixel, 0/0 in its tangent). The
// tangent there is its limit from inside the curve: every pixel of every core is finite, the
// normals of the end ring are unit vectors, and at the regular start u is kept as it is.
TEST(Curves, ABezierHandleOnItsEndPointHasTheLimitTangent) {
  const std::string text =
      "[camera]\neye = [0, 0, 3]\n[image]\nwidth = 8\nheight = 8\n[[lights]]\n"
      "type = \"directional\"\ndirection = [0, 0, -1]\n[[objects]]\nshape = \"curve\"\n"
      "basis = \"bezier\"\npoints = [[5, 5, 0], [0, 0, 0], [1, 1, 0], [1, 1, 0]]\nradius = 5.2\n";
  const SceneFile s = test::scene_from_toml(text);
  const CubicCurve& curve = s.scene.objects[0].shape.curve;
  EXPECT_EQ(curve.regular_u(0.0), 0.0);
  EXPECT_LT(curve.regular_u(1.0), 1.0);
  // Just before the end the curve moves along −c″(1) = (1, 1, 0)/√2's direction.
  const glm::dvec3 t = curve.tangent(1.0);
  EXPECT_NEAR(t.x, std::sqrt(0.5), 1e-4);
  EXPECT_NEAR(t.y, std::sqrt(0.5), 1e-4);
  for (double phi = 0; phi < 6.3; phi += 0.5) {  // round the end ring, ⟂ the tangent
    const glm::dvec3 radial(std::cos(phi) * std::sqrt(0.5), -std::cos(phi) * std::sqrt(0.5),
                            std::sin(phi));
    const glm::dvec3 n = curve.normal(1.0, glm::dvec3(1, 1, 0) + 5.2 * radial);
    EXPECT_NEAR(glm::length(n), 1.0, 1e-12) << phi;
  }
  const PreparedScene ps = prepare(s);
  for (const Core core : {Core::Reference, Core::Raycast, Core::Scanline}) {
    const Image im =
        render_frame(ps, FrameOptions().with_core(core).with_threads(1).with_scene(&s.scene)).image;
    for (const glm::vec3& p : im.pixels)
      ASSERT_TRUE(std::isfinite(p.x + p.y + p.z)) << name_of(core);
  }
}

// The reference's own tessellation of a curve (65,536 triangles a span) is budgeted: a 300-point
// curve is refused before anything is prepared, located at its object, in render, compare and
// sweep — not grown past gigabytes.
TEST(Curves, TheReferencesTessellationIsBudgetedAndRefusedUpFront) {
  test::TempDir dir;
  std::string points;
  for (int i = 0; i < 300; ++i) points += fmt::format("{}[{}, {}, 0]", i ? ", " : "", i, i % 2);
  dir.write("long.toml", "[image]\nwidth = 32\nheight = 32\n[[objects]]\nshape = \"curve\"\n"
                         "points = [" + points + "]\nradius = 0.1\n");
  const std::string scene = (dir / "long.toml").string();
  const std::string want = fmt::format(
      "shadelab: error: {}:4:1: objects[0] (curve): the reference core's fine tessellation (297 "
      "spans of {} triangles) comes to {:.3g} triangles, more than the {:.3g} it builds: give "
      "the curve fewer control points\n",
      scene, 2 * ReferenceCore::kCurveSegments * ReferenceCore::kCurveSides,
      297.0 * 2 * ReferenceCore::kCurveSegments * ReferenceCore::kCurveSides,
      double(kMaxReferenceTriangles));
  for (const std::string& command :
       {fmt::format("render {} --core reference -q -o {}", scene, (dir / "x.png").string()),
        fmt::format("compare {} --a raycast --b reference -q", scene),
        fmt::format("sweep {} -q -o {}", scene, (dir / "sweep").string())}) {
    SCOPED_TRACE(command);
    const test::CliResult r = test::run_cli(command);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err, want);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
  // What the reference would build is in the frame's memory estimate.
  SceneFile s = test::scene_from_toml("[[objects]]\nshape = \"curve\"\npoints = [[0, 0, 0], [1, 0, "
                                  "0], [2, 1, 0], [3, 0, 0], [4, 1, 0]]\n");
  EXPECT_EQ(reference_triangles(s.scene),
            2u * 2 * ReferenceCore::kCurveSegments * ReferenceCore::kCurveSides);
  EXPECT_GE(estimate_frame_memory(s.scene, s.render, Core::Reference).core,
            100 * reference_triangles(s.scene));
}

}  // namespace
}  // namespace shadelab
