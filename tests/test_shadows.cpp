// Shadows held to closed forms: a sphere over a plane under a point light, classified pixel by
// pixel by the segment from the plane's point to the light against the true sphere — computed
// here with its own camera, sharing nothing with the cores. Each core's shadow is found by
// rendering with and without `shadows = true`: a pixel the shadow darkens is in it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include <fmt/format.h>

#include "cores/shadow_casters.h"
#include "cores/shadow_maps.h"
#include "shadelab/image.h"
#include "shadelab/mesh.h"
#include "shadelab/names.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "shadelab/shapes.h"
#include "util.h"

namespace shadelab {
namespace {

constexpr int kW = 320, kH = 240;

struct ShadowScene {
  glm::dvec3 offset{0.0};  // added to every position: the scene far from the origin
  int stacks = 128;        // the sphere's tessellation (slices twice as many)
  double gap = 0.25;       // between the sphere and the plane
  glm::dvec3 light{-2.0, 5.0, 1.5};
  bool directional = false;  // then `light` is the direction the light travels
  glm::dvec3 eye{0.0, 3.5, 6.0}, look_at{0.0, 0.6, 0.0};
  std::string render;  // more [render] keys
};

std::string vec(const glm::dvec3& v) { return fmt::format("[{:.17g}, {:.17g}, {:.17g}]", v.x, v.y, v.z); }

std::string scene_toml(const ShadowScene& s, bool shadows) {
  const glm::dvec3 o = s.offset;
  return fmt::format(
      "ambient = [0.1, 0.1, 0.1]\n"
      "[camera]\neye = {}\nlook_at = {}\nfov_y = 40\n"
      "[image]\nwidth = {}\nheight = {}\n"
      "[render]\n{}\n"
      "[[lights]]\ntype = \"{}\"\n{} = {}\nshadows = {}\n"
      "[[objects]]\nshape = \"sphere\"\nradius = 1.0\nstacks = {}\nslices = {}\ntranslate = {}\n"
      "[[objects]]\nshape = \"plane\"\nsize = 12.0\nsubdivisions = 8\ntranslate = {}\n",
      vec(s.eye + o), vec(s.look_at + o), kW, kH, s.render,
      s.directional ? "directional" : "point", s.directional ? "direction" : "position",
      vec(s.directional ? s.light : s.light + o), shadows, s.stacks,
      2 * s.stacks, vec(o + glm::dvec3(0, 1 + s.gap, 0)), vec(o));
}

Image render_with(const ShadowScene& s, bool shadows, Core core, const std::string& shading = "phong") {
  ShadowScene t = s;
  t.render += fmt::format("shading = \"{}\"\n", shading);
  const SceneFile scene = test::scene_from_toml(scene_toml(t, shadows));
  const PreparedScene ps = prepare(scene);
  return render_frame(ps, FrameOptions().with_core(core).with_scene(&scene.scene)).image;
}

// What the closed form sees through image point (px, py): 0 the background, 1 the sphere, 2 the
// lit plane, 3 the plane in the sphere's shadow; and the sphere's N·L at its point.
struct Seen {
  int what = 0;
  double n_dot_l = 0;
};

Seen closed_form(const ShadowScene& s, double px, double py) {
  const glm::dvec3 eye = s.eye, fwd = glm::normalize(s.look_at - s.eye);
  const glm::dvec3 right = glm::normalize(glm::cross(fwd, glm::dvec3(0, 1, 0)));
  const glm::dvec3 up = glm::cross(right, fwd);
  const double ty = std::tan(20.0 * M_PI / 180.0), tx = ty * kW / kH;
  const glm::dvec3 d = glm::normalize(fwd + right * ((2 * px / kW - 1) * tx) + up * ((1 - 2 * py / kH) * ty));
  const glm::dvec3 c(0, 1 + s.gap, 0);
  // The sphere: the nearest root of |eye + t d − c|² = 1.
  const glm::dvec3 oc = eye - c;
  const double b = glm::dot(oc, d), disc = b * b - (glm::dot(oc, oc) - 1);
  const double t_sphere = disc >= 0 ? -b - std::sqrt(disc) : HUGE_VAL;
  const double t_plane = d.y < 0 ? -eye.y / d.y : HUGE_VAL;
  const glm::dvec3 on_plane = eye + t_plane * d;
  const bool plane = t_plane < HUGE_VAL && std::abs(on_plane.x) <= 6 && std::abs(on_plane.z) <= 6;
  if (t_sphere < (plane ? t_plane : HUGE_VAL)) {
    const glm::dvec3 p = eye + t_sphere * d, n = p - c;
    return {1, glm::dot(n, glm::normalize(s.light - p))};
  }
  if (!plane) return {};
  // In shadow when the segment to the light passes within 1 of the sphere's centre.
  const glm::dvec3 to = s.light - on_plane;
  const double along = std::clamp(glm::dot(c - on_plane, to) / glm::dot(to, to), 0.0, 1.0);
  const bool shadowed = glm::length(on_plane + along * to - c) < 1.0;
  return {shadowed ? 3 : 2, 0};
}

// Whether pixel (x, y) is at least 1.5 pixels from every boundary the closed form has: what it
// sees is the same at its centre and 1.5 pixels away in eight directions.
bool away_from_boundaries(const ShadowScene& s, int x, int y, Seen& centre) {
  centre = closed_form(s, x + 0.5, y + 0.5);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if (closed_form(s, x + 0.5 + 1.5 * dx, y + 0.5 + 1.5 * dy).what != centre.what) return false;
  return true;
}

struct Score {
  std::size_t plane = 0, wrong = 0, shadowed = 0;
  double fraction() const { return plane ? double(wrong) / double(plane) : 1.0; }
};

// The plane's pixels whose shadow the core got wrong: those away from boundaries, or with
// `everywhere` every pixel whose centre sees the plane (a shadow map's error is at the edge).
Score score(const ShadowScene& s, Core core, const std::string& shading = "phong",
            bool everywhere = false) {
  const Image lit = render_with(s, false, core, shading), shadowed = render_with(s, true, core, shading);
  Score sc;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      Seen seen;
      const bool away = away_from_boundaries(s, x, y, seen);
      if (!(away || everywhere) || seen.what < 2) continue;
      const bool dark = glm::length(lit.at(x, y) - shadowed.at(x, y)) > 1e-3f;
      ++sc.plane;
      sc.shadowed += seen.what == 3;
      sc.wrong += dark != (seen.what == 3);
    }
  return sc;
}

// The ray-cast and reference cores' shadows on the plane agree with the closed form on all but
// 0.1 % of its pixels (away from the 1.5-pixel band at each boundary), near the origin and 10⁵
// from it, in every shading mode: a shadow's edge is as sharp in flat and Gouraud as in Phong.
TEST(Shadows, RayTracedShadowsOfASphereOnAPlaneAreTheClosedForms) {
  for (const glm::dvec3 offset : {glm::dvec3(0.0), glm::dvec3(1e5, -1e5, 1e5)}) {
    for (const Core core : {Core::Raycast, Core::Reference}) {
      for (const char* shading : {"flat", "gouraud", "phong"}) {
        if (core == Core::Reference && std::string(shading) != "phong") continue;  // surfaces
        SCOPED_TRACE(fmt::format("offset {}, {}, {}", offset.x, core == Core::Raycast ? "raycast" : "reference", shading));
        ShadowScene s;
        s.offset = offset;
        const Score sc = score(s, core, shading);
        EXPECT_GT(sc.plane, std::size_t(kW * kH / 3));
        EXPECT_GT(sc.shadowed, sc.plane / 50);  // the shadow is there to be got right
        EXPECT_LE(sc.fraction(), 0.001) << sc.wrong << " of " << sc.plane;
      }
    }
  }
}

// The scanline core's shadow maps converge on the same closed form: misclassified pixels of the
// whole plane (the band at the shadow's edge too: where a map errs) fall from a 256² map through
// 1024² to 4096²; away from the band they are at most 0.5 % at 4096².
TEST(Shadows, ShadowMapsConvergeOnTheClosedFormAsTheyGrow) {
  double last = 1.0;
  for (const int size : {256, 1024, 4096}) {
    SCOPED_TRACE(size);
    ShadowScene s;
    s.light = {-6.0, 14.0, 4.5};  // far: a coarse map's texel spans pixels of the shadow's edge
    s.render = fmt::format("shadow_map = {}\n", size);
    const Score all = score(s, Core::Scanline, "phong", true);
    std::printf("shadow map %d: %zu of %zu plane pixels wrong\n", size, all.wrong, all.plane);
    EXPECT_LT(all.fraction(), last) << all.wrong << " of " << all.plane;
    last = all.fraction();
    if (size == 4096) {
      const Score away = score(s, Core::Scanline);
      EXPECT_LE(away.fraction(), 0.005) << away.wrong << " of " << away.plane;
    }
  }
}

// No self-shadowing where the light reaches: on the sphere, wherever the true N·L exceeds 0.15
// (away from its outline), the shadowed image is the unshadowed one — for a fine sphere in
// every core, and for a coarse one (8 stacks) in Phong and Gouraud, whose interpolated normals
// light points its own facets hide (the shadow terminator).
TEST(Shadows, NoSelfShadowWhereTheSurfaceFacesTheLight) {
  struct Case {
    Core core;
    int stacks;
    const char* shading;
  };
  for (const Case c : {Case{Core::Raycast, 128, "phong"}, Case{Core::Scanline, 128, "phong"},
                       Case{Core::Reference, 128, "phong"}, Case{Core::Raycast, 8, "phong"},
                       Case{Core::Raycast, 8, "gouraud"}, Case{Core::Scanline, 8, "phong"}}) {
    SCOPED_TRACE(fmt::format("core {}, {} stacks, {}", int(c.core), c.stacks, c.shading));
    ShadowScene s;
    s.stacks = c.stacks;
    const Image lit = render_with(s, false, c.core, c.shading);
    const Image shadowed = render_with(s, true, c.core, c.shading);
    std::size_t facing = 0, darkened = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        Seen seen;
        if (!away_from_boundaries(s, x, y, seen) || seen.what != 1 || seen.n_dot_l <= 0.15) continue;
        ++facing;
        darkened += glm::length(lit.at(x, y) - shadowed.at(x, y)) > 1e-6f;
      }
    EXPECT_GT(facing, 2000u);
    EXPECT_EQ(darkened, 0u) << "of " << facing;
  }
}

// Two-sided lighting makes a mesh's winding no matter, shadows included: a coarse sphere (6
// stacks) written as an OFF wound outwards and the same wound inside out (the CGAL head is)
// render the same shadowed image, in Phong and Gouraud, in both triangle cores. Before, the
// terminator's lift took the inside-out mesh's inward normals as they were and left its points
// on their flat triangles, which their neighbours then shadowed: whole triangles went dark.
TEST(Shadows, AMeshWoundInsideOutCastsTheSameShadows) {
  test::TempDir dir;
  const Mesh sphere = make_sphere(1.0, 6, 12);
  for (const bool inside_out : {false, true}) {
    std::string off = fmt::format("OFF\n{} {} 0\n", sphere.positions.size(), sphere.triangles.size());
    for (const glm::vec3& v : sphere.positions) off += fmt::format("{} {} {}\n", v.x, v.y, v.z);
    for (const glm::uvec3& t : sphere.triangles)
      off += inside_out ? fmt::format("3 {} {} {}\n", t.x, t.z, t.y) : fmt::format("3 {} {} {}\n", t.x, t.y, t.z);
    dir.write(inside_out ? "in.off" : "out.off", off);
  }
  for (const char* mode : {"phong", "gouraud"})
    for (const char* core : {"raycast", "scanline"}) {
      SCOPED_TRACE(fmt::format("{} {}", mode, core));
      Image images[2];
      for (int k = 0; k < 2; ++k) {
        const std::string out = (dir / fmt::format("{}.exr", k)).string();
        const test::CliResult r = test::run_cli(fmt::format(
            "render {} --shadows --shading {} --core {} --width 160 --height 90 -q -o {}",
            (dir / (k ? "in.off" : "out.off")).string(), mode, core, out));
        ASSERT_EQ(r.exit_code, 0) << r.err;
        images[k] = read_image(out);
      }
      std::size_t apart = 0;
      for (std::size_t i = 0; i < images[0].pixels.size(); ++i)
        apart += glm::length(images[0].pixels[i] - images[1].pixels[i]) > 1e-4f;
      EXPECT_EQ(apart, 0u);
    }
}

// No acne 10⁶ from the origin: a plane alone under a light 30° above its horizon shadows none of
// itself, in the ray-cast and reference cores.
TEST(Shadows, NoAcneFarFromTheOrigin) {
  for (const Core core : {Core::Raycast, Core::Reference}) {
    SCOPED_TRACE(int(core));
    const glm::dvec3 o(1e6, 1e6, -1e6);
    const auto toml = [&](bool shadows) {
      return fmt::format(
          "[camera]\neye = {}\nlook_at = {}\n[image]\nwidth = 160\nheight = 120\n"
          "[[lights]]\nposition = {}\nshadows = {}\n"
          "[[objects]]\nshape = \"plane\"\nsize = 10.0\ntranslate = {}\n",
          vec(o + glm::dvec3(0, 2, 4)), vec(o), vec(o + glm::dvec3(-8.66, 5, 0)), shadows, vec(o));
    };
    Image im[2];
    for (int i = 0; i < 2; ++i) {
      const SceneFile scene = test::scene_from_toml(toml(i == 1));
      const PreparedScene ps = prepare(scene);
      im[i] = render_frame(ps, FrameOptions().with_core(core).with_scene(&scene.scene)).image;
    }
    std::size_t plane = 0, differ = 0;
    for (std::size_t p = 0; p < im[0].pixels.size(); ++p) {
      if (im[0].pixels[p] == glm::vec3(0.f)) continue;
      ++plane;
      differ += im[0].pixels[p] != im[1].pixels[p];
    }
    EXPECT_GT(plane, im[0].pixels.size() / 3);
    EXPECT_EQ(differ, 0u) << "of " << plane;
  }
}

// The ray-cast core agrees with the reference on a shadowed scene of shapes, as compare judges.
TEST(Shadows, CompareRaycastWithReferencePassesOnAShadowedScene) {
  test::TempDir dir;
  ShadowScene s;
  s.stacks = 256;
  const auto scene = dir.write("s.toml", scene_toml(s, true));
  const test::CliResult r =
      test::run_cli(fmt::format("compare {} --a raycast --b reference --fail 0.02 --failpercent 0.5", scene.string()));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
}

// Bad shadow input gets located errors: a map size out of range, an even filter, --shadows on
// a scene without lights (and maps that cannot fit in memory: the next test).
TEST(Shadows, BadShadowInputIsLocated) {
  EXPECT_EQ(test::parse_error("[render]\nshadow_map = -5\n"),
            "test.toml:2:14: render.shadow_map must be an integer from 16 to 16384");
  EXPECT_EQ(test::parse_error("[render]\nshadow_pcf = 4\n"),
            "test.toml:2:14: render.shadow_pcf must be odd (1, 3, 5, … 15): k × k texels round the "
            "sample's");
  EXPECT_EQ(test::parse_error("[[lights]]\nshadows = 1\n"),
            "test.toml:2:11: lights[0].shadows must be true or false");
  test::TempDir dir;
  const auto dark = dir.write("dark.toml", "[[objects]]\nshape = \"sphere\"\n");
  const test::CliResult none = test::run_cli(fmt::format("render {} --shadows -o {}", dark.string(),
                                                         (dir / "x.png").string()));
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_EQ(none.err, fmt::format("shadelab: error: {}: --shadows: the scene has no light to cast "
                                  "them (ambient light alone casts none)\n",
                                  dark.string()));
  // Objects shared between processes cannot shadow one another: refused, tiles suggested.
  const auto lit = dir.write("lit.toml", "[[lights]]\nshadows = true\n[[objects]]\nshape = \"sphere\"\n");
  const test::CliResult shared = test::run_cli(fmt::format(
      "render {} --distribute objects -o {}", lit.string(), (dir / "x.png").string()));
  EXPECT_EQ(shared.exit_code, 2);
  EXPECT_EQ(shared.err, fmt::format("shadelab: error: {}: --distribute objects cannot cast shadows "
                                    "(a rank has only its objects to cast them); share the tiles "
                                    "instead\n",
                                    lit.string()));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

// Maps that cannot fit in memory are refused before any is made: exit 3, the estimate's
// breakdown naming them, no image.
TEST(Shadows, MapsBeyondTheMemoryAreRefused) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ulimit -v and AddressSanitizer's shadow do not mix";
#endif
  test::TempDir dir;
  const auto lit = dir.write("lit.toml", "[[lights]]\nshadows = true\n[[objects]]\nshape = \"sphere\"\n");
  const test::CliResult big = test::run_cli(
      fmt::format("render {} --core scanline --shadow-map 16384 -o {}", lit.string(),
                  (dir / "x.png").string()),
      "ulimit -v 4000000;");
  EXPECT_EQ(big.exit_code, 3);
  EXPECT_NE(big.err.find("shadow maps 6 GiB"), std::string::npos) << big.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// Percentage-closer filtering: the scanline core's visibility takes fractions of k × k tests at
// a shadow's edge, stays 0 or 1 away from it (where the one-test map says the same), and lies in
// [0, 1] everywhere.
TEST(Shadows, PcfFiltersTheEdgeIntoFractions) {
  ShadowScene s;
  s.render = "shadow_map = 512\n";
  const auto visibilities = [&](const std::string& extra) {
    ShadowScene t = s;
    t.render += extra;
    const SceneFile scene = test::scene_from_toml(scene_toml(t, true));
    const PreparedScene ps = prepare(scene);
    return render_frame(ps, FrameOptions().with_core(Core::Scanline).with_shadows(true)).shadows;
  };
  const std::vector<float> one = visibilities(""), pcf = visibilities("shadow_filter = \"pcf\"\nshadow_pcf = 5\n");
  ASSERT_EQ(one.size(), std::size_t(kW * kH));
  ASSERT_EQ(pcf.size(), one.size());
  std::size_t fractions = 0, hit = 0, same = 0;
  for (std::size_t i = 0; i < one.size(); ++i) {
    if (one[i] < 0.f) continue;
    ++hit;
    EXPECT_TRUE(one[i] == 0.f || one[i] == 1.f);
    EXPECT_GE(pcf[i], 0.f);
    EXPECT_LE(pcf[i], 1.f);
    fractions += pcf[i] > 0.f && pcf[i] < 1.f;
    same += pcf[i] == one[i];
  }
  EXPECT_GT(fractions, 50u);           // the edge's samples
  EXPECT_LT(fractions, hit / 20);      // and only they
  EXPECT_GT(same, hit - hit / 20);     // elsewhere the filter agrees with the one test
}

// Holds `ps`'s windowed shadow maps to whole faces: every texel of each face's window the same
// float as the whole face's there — or −∞ where the whole face holds a planar caster that
// nothing lies behind (shadow_casters), which the windowed maps leave out: along the light's
// rays it is met after every other caster, so that elsewhere the nearest key is the same — and
// every sample's visibility the same bit for bit; returns the windows' texels. Each scene is
// held so twice: with such planes left out, and with every object a caster (whose windows then
// hold a plane's edges too, where they pass through texel centres).
// A caster beside a point light, nearer than the scene's size but farther than the light's near
// plane (about 6·10⁻⁵ here): a wall whose face is 10⁻³ from the light, from the ground to twice
// its height. The cube face that looks down sees the wall edge-on through the light, its two
// triangles cut by the near plane into the pieces in front of it. The ground beyond the wall
// (x > 0) is shadowed, the ground on the light's side lit — the segment to the light, as a
// closed form, with this test's own camera — wherever the face looking down holds the lookup
// (|x|, |z| < 1, the light 1 above the ground), away from the wall (|x| ≥ 0.05).
TEST(Shadows, ACasterBesideTheLightIsClippedAtTheNearPlane) {
  const glm::dvec3 eye(0.0, 6.0, 3.0);
  const auto toml = [&](bool shadows) {
    return fmt::format(
        "ambient = [0.1, 0.1, 0.1]\n[camera]\neye = {}\nlook_at = [0, 0, 0]\nfov_y = 40\n"
        "[image]\nwidth = {}\nheight = {}\n[render]\ncore = \"scanline\"\n"
        "shading = \"flat\"\n[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\n"
        "shadows = {}\n[[objects]]\nshape = \"cube\"\nsize = 1.0\n"
        "scale = [0.02, 2.0, 4.0]\ntranslate = [0.011, 1.0, 0.0]\n"
        "[[objects]]\nshape = \"plane\"\nsize = 4.0\nsubdivisions = 4\n",
        vec(eye), kW, kH, shadows);
  };
  const auto image = [&](bool shadows) {
    const SceneFile scene = test::scene_from_toml(toml(shadows));
    const PreparedScene ps = prepare(scene);
    return render_frame(ps, FrameOptions().with_core(Core::Scanline).with_scene(&scene.scene))
        .image;
  };
  const Image lit = image(false), shadowed = image(true);
  const glm::dvec3 fwd = glm::normalize(-eye);
  const glm::dvec3 right = glm::normalize(glm::cross(fwd, glm::dvec3(0, 1, 0)));
  const glm::dvec3 up = glm::cross(right, fwd);
  const double ty = std::tan(20.0 * M_PI / 180.0), tx = ty * kW / kH;
  std::size_t beyond = 0, beside = 0, wrong = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const glm::dvec3 d = fwd + right * ((2 * (x + 0.5) / kW - 1) * tx) +
                           up * ((1 - 2 * (y + 0.5) / kH) * ty);
      const glm::dvec3 p = eye + (-eye.y / d.y) * d;  // on the ground (every ray falls)
      if (std::abs(p.x) < 0.05 || std::abs(p.x) > 0.9 || std::abs(p.z) > 0.9) continue;
      const bool dark = glm::length(lit.at(x, y) - shadowed.at(x, y)) > 1e-3f;
      (p.x > 0 ? beyond : beside) += 1;
      wrong += dark != (p.x > 0);
    }
  EXPECT_GT(beyond, 2000u);
  EXPECT_GT(beside, 2000u);
  EXPECT_EQ(wrong, 0u) << "of " << beyond + beside;
}

std::size_t expect_windows_hold_whole_faces_once(PreparedScene& ps);
std::size_t expect_windows_hold_whole_faces(PreparedScene& ps) {
  ps.shadow_maps.leave_out_planes = false;
  {
    SCOPED_TRACE("every object a caster");
    expect_windows_hold_whole_faces_once(ps);
  }
  ps.shadow_maps.leave_out_planes = true;
  return expect_windows_hold_whole_faces_once(ps);
}
std::size_t expect_windows_hold_whole_faces_once(PreparedScene& ps) {
  ps.shadow_maps.windows = false;
  ShadowMaps whole(ps, ps.shadow_maps);
  whole.render(2);
  const auto visibilities = [&] {
    return render_frame(ps, FrameOptions().with_core(Core::Scanline).with_shadows(true)).shadows;
  };
  const std::vector<float> whole_visibility = visibilities();
  ps.shadow_maps.windows = true;
  ShadowMaps windowed(ps, ps.shadow_maps);
  windowed.render(2);
  const std::vector<float> windowed_visibility = visibilities();

  const int size = ps.shadow_maps.size;
  std::size_t faces = 0, texels = 0, differ = 0, left_out = 0;
  for (std::size_t l = 0; l < whole.faces().size(); ++l)
    for (std::size_t f = 0; f < whole.faces()[l].size(); ++f) {
      const ShadowMaps::Face &a = windowed.faces()[l][f], &b = whole.faces()[l][f];
      EXPECT_EQ(b.w, size);
      EXPECT_EQ(b.h, size);
      EXPECT_LE(a.x0 + a.w, size);
      EXPECT_LE(a.y0 + a.h, size);
      ++faces, texels += std::size_t(a.w) * std::size_t(a.h);
      for (int y = 0; y < a.h; ++y)
        for (int x = 0; x < a.w; ++x) {
          const float p = a.depth[std::size_t(y) * std::size_t(a.w) + std::size_t(x)];
          const float q = b.depth[std::size_t(y + a.y0) * std::size_t(size) + std::size_t(x + a.x0)];
          const bool same = std::memcmp(&p, &q, sizeof(float)) == 0;
          left_out += !same && p == -HUGE_VALF;
          differ += !same && p != -HUGE_VALF;
        }
    }
  EXPECT_EQ(differ, 0u) << "texels of the windows";
  const std::vector<std::vector<char>> casts = shadow_casters(ps);
  const bool all_cast = !ps.shadow_maps.leave_out_planes ||
                        std::all_of(casts.begin(), casts.end(), [](const std::vector<char>& c) {
                          return std::all_of(c.begin(), c.end(), [](char x) { return x != 0; });
                        });
  if (all_cast) {
    EXPECT_EQ(left_out, 0u) << "texels left out with every object a caster";
  }
  EXPECT_EQ(whole.texels(), faces * std::size_t(size) * std::size_t(size));
  EXPECT_EQ(windowed.texels(), texels);

  EXPECT_EQ(windowed_visibility.size(), whole_visibility.size());
  std::size_t samples_differ = 0, shadowed = 0;
  for (std::size_t i = 0; i < whole_visibility.size() && i < windowed_visibility.size(); ++i) {
    samples_differ += std::memcmp(&windowed_visibility[i], &whole_visibility[i], sizeof(float)) != 0;
    shadowed += whole_visibility[i] == 0.f;
  }
  EXPECT_EQ(samples_differ, 0u) << "samples' visibilities";
  EXPECT_GT(shadowed, 100u);  // the shadow is in the picture: the test looks at some
  return texels;
}

// The scanline core renders of each face of a shadow map only the window that the points the
// camera can see look up (find_windows): it holds what the whole face holds there, texel for
// texel, and every sample's visibility is the same bit for bit as with whole faces — the
// standard scene, the light inside the view, a close-up of the shadow (where most of the cube
// is unseen), coarse facets (whose samples the terminator's lift moves furthest off them) in
// Gouraud and Phong, flat, PCF's wider reach, far from the origin, under a directional light,
// and scenes/shadows.toml (whose plane's edges pass through texel centres: a window scanned
// from other row starts than the whole face's once rounded three of them the other way). The
// close-ups' cube maps hold under a quarter of six whole faces' texels.
TEST(Shadows, MapWindowsHoldWhatWholeFacesHoldWhereTheCameraLooks) {
  constexpr int kSize = 512;
  ShadowScene close_up;  // the shadow's far edge and the sphere's foot
  close_up.eye = {2.5, 1.0, 0.5}, close_up.look_at = {1.0, 0.0, -1.0};
  ShadowScene light_in_view;
  light_in_view.light = {1.5, 2.2, 2.0};
  ShadowScene coarse_gouraud = close_up;  // coarse facets: the terminator's lift is long
  coarse_gouraud.stacks = 8, coarse_gouraud.render = "shading = \"gouraud\"\n";
  ShadowScene coarse_phong = close_up;
  coarse_phong.stacks = 8;
  ShadowScene flat = close_up;
  flat.render = "shading = \"flat\"\n";
  ShadowScene pcf = close_up;
  pcf.render = "shadow_filter = \"pcf\"\nshadow_pcf = 7\n";
  ShadowScene far_away;
  far_away.offset = {3000.0, -2000.0, 5000.0};
  ShadowScene directional;
  directional.directional = true, directional.light = {0.3, -1.0, -0.2};
  ShadowScene directional_close = close_up;
  directional_close.directional = true, directional_close.light = {0.3, -1.0, -0.2};
  const std::pair<const char*, ShadowScene> cases[] = {
      {"standard", ShadowScene{}}, {"light in view", light_in_view}, {"close-up", close_up},
      {"coarse Gouraud", coarse_gouraud}, {"coarse Phong", coarse_phong}, {"flat", flat},
      {"pcf 7", pcf}, {"far away", far_away}, {"directional", directional},
      {"directional close-up", directional_close}};
  for (const auto& [name, base] : cases) {
    SCOPED_TRACE(name);
    ShadowScene s = base;
    s.render += fmt::format("shadow_map = {}\n", kSize);
    const SceneFile scene = test::scene_from_toml(scene_toml(s, true));
    PreparedScene ps = prepare(scene);
    const std::size_t texels = expect_windows_hold_whole_faces(ps);
    const std::size_t all = (s.directional ? 1 : 6) * std::size_t(kSize) * kSize;
    std::printf("%s: %zu of %zu texels\n", name, texels, all);
    if (s.eye == close_up.eye && !s.directional) {
      EXPECT_LT(texels, all / 4);
    }
  }
  SCOPED_TRACE("scenes/shadows.toml");
  PreparedScene ps = prepare(load_scene(test::source_dir() / "scenes/shadows.toml"));
  expect_windows_hold_whole_faces(ps);
}

// A planar object casts into the scanline core's maps only where something lies behind it from
// the light: the plane under the sphere with the light above (point or directional) does not,
// and faces that would hold only it are not rendered; with the light below the plane, the
// sphere sunk through it, or a directional light along the plane, it casts. (The sphere is
// object 0, the plane object 1.)
TEST(Shadows, APlaneThatNothingLiesBehindIsNoCaster) {
  const auto casters = [](const ShadowScene& s) {
    const PreparedScene ps = prepare(test::scene_from_toml(scene_toml(s, true)));
    return shadow_casters(ps);
  };
  const std::vector<std::vector<char>> above{{1, 0}}, casts{{1, 1}};
  ShadowScene below, sunk, directional, along;
  below.light = {-2.0, -5.0, 1.5};
  sunk.gap = -1.5;
  directional.directional = true, directional.light = {0.3, -1.0, -0.2};
  along.directional = true, along.light = {1.0, 0.0, 0.0};
  EXPECT_EQ(casters(ShadowScene{}), above);
  EXPECT_EQ(casters(directional), above);
  EXPECT_EQ(casters(below), casts);
  EXPECT_EQ(casters(sunk), casts);
  EXPECT_EQ(casters(along), casts);
  // Above the plane: a face that would hold the plane alone (where the camera sees it) holds
  // nothing and is not rendered; every face rendered holds a caster.
  ShadowScene s;
  s.render = "shadow_map = 256\n";
  PreparedScene ps = prepare(test::scene_from_toml(scene_toml(s, true)));
  ShadowMaps windowed(ps, ps.shadow_maps);
  windowed.render(2);
  ps.shadow_maps.windows = false;
  ShadowMaps whole(ps, ps.shadow_maps);
  whole.render(2);
  const auto finite = [](const ShadowMaps::Face& f) {
    return std::count_if(f.depth, f.depth + std::size_t(f.w) * std::size_t(f.h),
                         [](float k) { return k != -HUGE_VALF; });
  };
  int skipped = 0;
  for (std::size_t f = 0; f < 6; ++f) {
    const ShadowMaps::Face &a = windowed.faces()[0][f], &b = whole.faces()[0][f];
    if (a.w > 0) {
      EXPECT_GT(finite(a), 0) << "face " << f;
    }
    skipped += a.w == 0 && finite(b) > 0;
  }
  EXPECT_GT(skipped, 0);
}

// A shadow map's coverage held to its geometry: a sphere under a point light close above it
// (the sphere wide on the −y face, over several of its 64² tiles), the plane left out (nothing
// lies behind it). Every texel of each face's window whose centre lies inside a caster's
// projection — found here, in long double, by each triangle's edge functions over its own box,
// sharing nothing with the scan or its tiles — holds a key; every texel no caster's projection
// reaches holds none (−∞). Centres within 10⁻⁶ texel of an edge are not judged.
TEST(Shadows, AMapsKeysCoverWhatItsCastersProjectionsCover) {
  ShadowScene s;
  s.stacks = 64;
  s.light = {0.0, 3.75, 0.0};  // 2.5 above the sphere's centre: it spans ±24° of the −y face
  s.render = "shadow_map = 512\n";
  const PreparedScene ps = prepare(test::scene_from_toml(scene_toml(s, true)));
  ShadowMaps maps(ps, ps.shadow_maps);
  maps.render(2);
  const int size = ps.shadow_maps.size;
  ASSERT_EQ(size, 512);
  ASSERT_EQ(ps.objects, 2u);
  const std::uint32_t casters = ps.object_first[1];  // the sphere's triangles; the plane casts not
  using Real = long double;
  std::size_t covered = 0, empty = 0, faces = 0;
  for (const ShadowMaps::Face& f : maps.faces()[0]) {
    if (f.w == 0) continue;
    ++faces;
    ASSERT_FALSE(f.orthographic);
    // Per texel, the nearest key (1/z, affine across the map) of the casters whose projections
    // hold its centre by more than 10⁻⁶ texel, and of those that may hold it (−∞: none).
    std::vector<Real> sure(std::size_t(f.w) * std::size_t(f.h), -HUGE_VALL), may = sure;
    for (std::uint32_t t = 0; t < casters; ++t) {
      Real u[3], v[3], q[3];
      bool ahead = true, beyond = false;
      for (int j = 0; j < 3; ++j) {
        const glm::vec3 p = ps.positions[ps.triangles[t][j]] - f.origin;
        const Real x = Real(p.x) * f.right.x + Real(p.y) * f.right.y + Real(p.z) * f.right.z;
        const Real y = Real(p.x) * f.up.x + Real(p.y) * f.up.y + Real(p.z) * f.up.z;
        const Real z = Real(p.x) * f.forward.x + Real(p.y) * f.forward.y + Real(p.z) * f.forward.z;
        ahead = ahead && z > Real(f.near);
        beyond = beyond || std::abs(x) > 2 * z || std::abs(y) > 2 * z;
        u[j] = (x / z + 1) * size / 2, v[j] = (1 - y / z) * size / 2, q[j] = 1 / z;
      }
      ASSERT_TRUE(ahead) << "triangle " << t << " reaches the near plane";
      ASSERT_FALSE(beyond) << "triangle " << t << " is off the face";
      const Real area = (u[1] - u[0]) * (v[2] - v[0]) - (v[1] - v[0]) * (u[2] - u[0]);
      if (area == 0) continue;
      const int lo_x = std::max(0, int(std::floor(std::min({u[0], u[1], u[2]}))) - 1);
      const int hi_x = std::min(size, int(std::ceil(std::max({u[0], u[1], u[2]}))) + 1);
      const int lo_y = std::max(0, int(std::floor(std::min({v[0], v[1], v[2]}))) - 1);
      const int hi_y = std::min(size, int(std::ceil(std::max({v[0], v[1], v[2]}))) + 1);
      for (int Y = std::max(lo_y, f.y0); Y < std::min(hi_y, f.y0 + f.h); ++Y)
        for (int X = std::max(lo_x, f.x0); X < std::min(hi_x, f.x0 + f.w); ++X) {
          const Real cu = X + Real(0.5), cv = Y + Real(0.5);
          Real least = HUGE_VALL;  // the centre's least distance inside an edge (< 0: outside)
          Real key = 0;
          for (int j = 0; j < 3; ++j) {
            const int k = (j + 1) % 3, opposite = (j + 2) % 3;
            const Real eu = u[k] - u[j], ev = v[k] - v[j];
            const Real cross = eu * (cv - v[j]) - ev * (cu - u[j]);
            least = std::min(least, cross * (area > 0 ? 1 : -1) / std::sqrt(eu * eu + ev * ev));
            key += cross / area * q[opposite];  // the opposite corner's barycentric
          }
          const std::size_t at = std::size_t(Y - f.y0) * std::size_t(f.w) + std::size_t(X - f.x0);
          if (least > Real(1e-6)) sure[at] = std::max(sure[at], key);
          if (least >= Real(-1e-6)) may[at] = std::max(may[at], key);
        }
    }
    for (int y = 0; y < f.h; ++y)
      for (int x = 0; x < f.w; ++x) {
        const std::size_t at = std::size_t(y) * std::size_t(f.w) + std::size_t(x);
        const Real key = f.depth[at];
        const auto texel = [&] { return fmt::format("texel ({}, {})", f.x0 + x, f.y0 + y); };
        if (may[at] == -HUGE_VALL) {
          ++empty;
          EXPECT_EQ(key, -HUGE_VALL) << texel();
        } else if (sure[at] > -HUGE_VALL) {  // float's rounding of the key, and 10⁻⁵ more
          ++covered;
          EXPECT_GE(key, sure[at] * (1 - Real(1e-5))) << texel();
          EXPECT_LE(key, may[at] * (1 + Real(1e-5))) << texel();
        }
      }
  }
  EXPECT_EQ(faces, 1u);        // the −y face alone
  EXPECT_GT(covered, 20000u);  // the sphere's disc, over several tiles
  EXPECT_GT(empty, 1000u);     // round it, within the window
}

// In flat and Gouraud a sample's visibility of a shadowing light can matter only on a triangle
// whose layer of that light is not all zero (shadow_matters): ModeCache::shadow_lit marks
// exactly those — on a coarse sphere, where the terminator's triangles have lit and unlit
// corners (the test needs some: a mark from one corner alone would miss them).
TEST(Shadows, TheTrianglesWhoseLightCanBeShadowedAreMarked) {
  for (const char* shading : {"gouraud", "flat"}) {
    SCOPED_TRACE(shading);
    ShadowScene s;
    s.stacks = 12;
    s.render = fmt::format("shading = \"{}\"\n", shading);
    const PreparedScene ps = prepare(test::scene_from_toml(scene_toml(s, true)));
    const std::size_t per = std::string(shading) == "flat" ? 1 : 3, nt = ps.triangles.size();
    ASSERT_EQ(ps.cache.shadow_lit.size(), 1u);
    ASSERT_EQ(ps.cache.shadow_lit[0].size(), nt);
    const std::vector<glm::vec3>& colour = ps.cache.shadow_colour[0];
    ASSERT_EQ(colour.size(), per * nt);
    std::size_t marked = 0, mixed = 0;
    for (std::size_t t = 0; t < nt; ++t) {
      std::size_t lit = 0;
      for (std::size_t j = 0; j < per; ++j) lit += colour[per * t + j] != glm::vec3(0.f);
      EXPECT_EQ(ps.cache.shadow_lit[0][t] != 0, lit > 0) << "triangle " << t;
      marked += lit > 0;
      mixed += lit > 0 && lit < per;
    }
    EXPECT_GT(marked, nt / 4);
    EXPECT_LT(marked, nt);
    if (per == 3) {
      EXPECT_GT(mixed, 10u);  // the terminator's triangles
    }
  }
}

// A receiver's ball holds every point a sample on its triangle looks its shadow up from: the
// triangle's points, and those lifted onto the corners' tangent planes (the shadow terminator,
// written out here: p − Σ wᵢ·min(0, (p − cornerᵢ)·nᵢ)·nᵢ, the normals seen from either side)
// — on the fandisk, a CAD part of uneven triangles and creases, in Gouraud (corner normals) and
// flat (none, no lift). And the balls of a block (one vector loop) are those of its triangles
// one at a time, bit for bit.
TEST(Shadows, ReceiverBallsHoldTheLiftedPointsOfTheirTriangles) {
  Scene fandisk = model_scene(test::source_dir() / "scenes/models/fandisk.off");
  fandisk.lights[0].shadows = true;
  for (const ShadingMode mode : {ShadingMode::Gouraud, ShadingMode::Flat}) {
    SCOPED_TRACE(name_of(mode));
    RenderOptions options;
    options.shading = mode;
    const PreparedScene ps = prepare(fandisk, options);
    ASSERT_EQ(ps.cache.corner_normal.empty(), mode == ShadingMode::Flat);
    const std::size_t nt = ps.triangles.size();
    std::size_t lifted = 0;
    for (std::size_t first = 0; first < nt; first += kBallBlock) {
      const int count = int(std::min<std::size_t>(kBallBlock, nt - first));
      ReceiverBalls block;
      receiver_balls(ps, first, count, block);
      for (int k = 0; k < count; ++k) {
        const std::size_t t = first + std::size_t(k);
        const Ball one = receiver_ball(ps, t);
        EXPECT_EQ(std::memcmp(&one.c.x, &block.x[k], sizeof(double)), 0) << t;
        EXPECT_EQ(std::memcmp(&one.r, &block.r[k], sizeof(double)), 0) << t;
        const glm::dvec3 c[3] = {glm::dvec3(ps.positions[ps.triangles[t].x]),
                                 glm::dvec3(ps.positions[ps.triangles[t].y]),
                                 glm::dvec3(ps.positions[ps.triangles[t].z])};
        constexpr int kGrid = 6;
        for (int i = 0; i <= kGrid; ++i)
          for (int j = 0; i + j <= kGrid; ++j) {
            const double w[3] = {1.0 - double(i + j) / kGrid, double(i) / kGrid, double(j) / kGrid};
            const glm::dvec3 p = w[0] * c[0] + w[1] * c[1] + w[2] * c[2];
            for (const double side : {1.0, -1.0}) {  // the normals as seen from either side
              glm::dvec3 q = p;
              if (!ps.cache.corner_normal.empty())
                for (int m = 0; m < 3; ++m) {
                  const glm::dvec3 n =
                      side * glm::dvec3(ps.cache.corner_normal[3 * t + std::size_t(m)]);
                  q -= w[m] * std::min(0.0, glm::dot(p - c[m], n)) * n;
                }
              lifted += q != p;
              EXPECT_LE(glm::length(q - one.c), one.r) << "triangle " << t;
            }
          }
      }
    }
    if (!ps.cache.corner_normal.empty()) {
      EXPECT_GT(lifted, nt / 4);  // lifted points are there to hold
    }
  }
}

// The ray-cast core leaves lit, without a ray, the samples on triangles that no caster can
// shade (unshadowed_triangles): of a sphere over a plane, none of the sphere's and many of the
// plane's — and on each of those, no segment from a point of a barycentric grid over it to the
// light meets the sphere (the closed form). Three times: the standard scene; a sphere of radius
// 0.1 over a finer plane; and one of 0.01 whose shadow's centre falls on a vertex of the plane
// (at (0.625, 0, −0.5)), so that the triangles round it hold the shadow at a corner while their
// centres are many times the casters' ball away (a test that forgot a triangle's extent would
// pass them). With the light below the plane, every object casts and nothing is known lit.
TEST(Shadows, TrianglesNoCasterCanShadeAreKnownLit) {
  const glm::dvec3 eye(0.0, 3.5, 6.0), light(-2.0, 5.0, 1.5);
  glm::dvec3 centre(0.0, 1.25, 0.0);
  const auto scene = [&](double radius, double size, int subdivisions, const glm::dvec3& at) {
    return fmt::format(
        "[camera]\neye = {}\nlook_at = [0.0, 0.6, 0.0]\nfov_y = 40\n[image]\nwidth = 320\n"
        "height = 180\n[[lights]]\ntype = \"point\"\nposition = {}\nshadows = true\n"
        "[[objects]]\nshape = \"sphere\"\nradius = {}\nstacks = 16\nslices = 32\ntranslate = {}\n"
        "[[objects]]\nshape = \"plane\"\nsize = {}\nsubdivisions = {}\n",
        vec(eye), vec(at), radius, vec(centre), size, subdivisions);
  };
  // The last sphere's centre: 3/4 of the way from the light to the vertex (0.625, 0, −0.5).
  const glm::dvec3 on_vertex = light + 0.75 * (glm::dvec3(0.625, 0.0, -0.5) - light);
  for (const auto& [radius, size, subdivisions, at] :
       std::vector<std::tuple<double, double, int, glm::dvec3>>{
           {1.0, 12.0, 8, centre}, {0.1, 4.0, 32, centre}, {0.01, 4.0, 32, on_vertex}}) {
    SCOPED_TRACE(fmt::format("sphere of radius {}", radius));
    centre = at;
    const PreparedScene ps =
        prepare(test::scene_from_toml(scene(radius, size, subdivisions, light)));
    const std::vector<char> lit = unshadowed_triangles(ps, shadow_casters(ps), 2);
    ASSERT_EQ(lit.size(), ps.triangles.size());
    ASSERT_EQ(ps.objects, 2u);
    const std::uint32_t plane = ps.object_first[1], end = ps.object_first[2];
    for (std::uint32_t t = 0; t < plane; ++t) EXPECT_FALSE(lit[t]) << "sphere triangle " << t;
    // Camera-relative, as the prepared scene: the sphere's centre and the light.
    const glm::dvec3 c = centre - eye, l(ps.lighting.lights[0].position);
    const auto blocked = [&](const glm::dvec3& p) {  // the segment p → light meets the sphere
      const glm::dvec3 d = l - p;
      const double t = std::clamp(glm::dot(c - p, d) / glm::dot(d, d), 0.0, 1.0);
      return glm::length(p + t * d - c) <= radius;
    };
    std::size_t known = 0, shaded = 0;
    for (std::uint32_t t = plane; t < end; ++t) {
      const glm::dvec3 a(ps.positions[ps.triangles[t].x]), b(ps.positions[ps.triangles[t].y]),
          v(ps.positions[ps.triangles[t].z]);
      bool any = false;
      constexpr int kGrid = 8;
      for (int i = 0; i <= kGrid; ++i)
        for (int j = 0; i + j <= kGrid; ++j)
          any = any || blocked(a + (double(i) / kGrid) * (b - a) + (double(j) / kGrid) * (v - a));
      shaded += any;
      if (!lit[t]) continue;
      ++known;
      EXPECT_FALSE(any) << "plane triangle " << t;
    }
    EXPECT_GT(known, (end - plane) / 4);
    EXPECT_GT(shaded, 0u);  // the sphere's shadow is on the plane
  }
  const PreparedScene under =
      prepare(test::scene_from_toml(scene(1.0, 12.0, 8, {-2.0, -5.0, 1.5})));
  EXPECT_TRUE(unshadowed_triangles(under, shadow_casters(under), 2).empty());
}

// A model's --shadows and --ground: info names the light that casts and the ground, which lies
// under the model's box and is not framed (the camera is the one without it).
TEST(Shadows, AModelsGroundAndKeyLight) {
  const std::string wuson = (test::source_dir() / "scenes/models/wuson.stl").string();
  const test::CliResult plain = test::run_cli("info " + wuson);
  const test::CliResult grounded = test::run_cli("info " + wuson + " --shadows --ground");
  ASSERT_EQ(grounded.exit_code, 0) << grounded.err;
  const auto line = [](const std::string& text, const std::string& start) {
    const std::size_t at = text.find(start);
    return at == std::string::npos ? std::string() : text.substr(at, text.find('\n', at) - at);
  };
  EXPECT_EQ(line(plain.out, "camera"), line(grounded.out, "camera"));
  EXPECT_NE(line(grounded.out, "  [0] point").find(", casts shadows"), std::string::npos) << grounded.out;
  EXPECT_EQ(line(grounded.out, "  [1] point").find("casts"), std::string::npos) << grounded.out;
  // The model's box reaches y = −0.000566 (as info gives it): the ground's plane is there.
  EXPECT_NE(line(grounded.out, "  objects[1] (the ground)").find("bounds (-7.395, -0.000566, -7.395)"),
            std::string::npos)
      << grounded.out;
  const test::CliResult refused = test::run_cli("info --ground");
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("--ground goes under a fitted camera's objects"), std::string::npos)
      << refused.err;
}

}  // namespace
}  // namespace shadelab
