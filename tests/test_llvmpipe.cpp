// Mesa's llvmpipe as a second oracle that shares no rasterization, ray casting, shading or
// resolve with shadelab: the bunny (75k triangles) at 1920×1080 drawn by llvmpipe through OSMesa
// (bench/llvmpipe.cpp: GLSL evaluating the illumination model per fragment for Phong, GL's fixed
// function for Gouraud) against shadelab's ray-cast and scanline cores, as 8-bit codes. Wherever
// both cover a pixel and its eight neighbours, the codes are within 1 (GL rounds its own colour
// to 8 bits; silhouettes are left out: GL and shadelab need not agree on which pixel centre a
// silhouette edge covers).
//
// Gouraud is held where GL's fixed function computes what shadelab does: Blinn's half vector
// (GL's), attenuation that never exceeds 1, and vertex colours that GL need not clamp — lights
// dim enough that no vertex is brighter than 1.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "util.h"
#ifdef SHADELAB_HAVE_OSMESA
#include "../bench/llvmpipe.h"
#endif

namespace shadelab {
namespace {

#ifdef SHADELAB_HAVE_OSMESA
SceneFile bunny(const char* shading, const char* specular) {
  return test::scene_from_toml(
      std::string("ambient = [0.08, 0.08, 0.08]\n[camera]\neye = [0.0, 0.35, 2.2]\n"
                  "look_at = [0.0, 0.0, 0.0]\nfov_y = 35\n[image]\nwidth = 1920\nheight = 1080\n"
                  "background = [0.0, 0.0, 0.0]\n[render]\nshading = \"") +
          shading + "\"\nspecular = \"" + specular +
          "\"\n[materials.clay]\nka = [0.75, 0.6, 0.45]\nkd = [0.6, 0.5, 0.4]\n"
          "ks = [0.25, 0.25, 0.25]\nns = 24\n[[lights]]\ntype = \"point\"\n"
          "position = [2.0, 3.0, 3.0]\nintensity = [0.5, 0.45, 0.4]\nattenuation = [1.0, 0.1, 0.0]\n"
          "[[lights]]\ntype = \"directional\"\ndirection = [1.0, 0.2, -1.0]\n"
          "intensity = [0.2, 0.22, 0.3]\n[[objects]]\nmesh = \"models/bunny.off\"\n"
          "material = \"clay\"\nnormals = \"average\"\n",
      test::source_dir() / "scenes");
}

int code(float v) { return int(std::lround(std::clamp(double(v), 0.0, 1.0) * 255.0)); }

void hold_against_llvmpipe(const char* shading, const char* specular) {
  const SceneFile file = bunny(shading, specular);
  const Scene& s = file.scene;
  // llvmpipe needs the vertex normals, which a Phong preparation keeps.
  RenderOptions with_normals = file.render;
  with_normals.shading = ShadingMode::Phong;
  const PreparedScene gl_ps = prepare(s, with_normals);
  bench::Llvmpipe::set_threads(2);
  const bench::Llvmpipe gl(gl_ps, file.render.shading, s.image.width, s.image.height);
  const PreparedScene ps = prepare(file);
  const int w = s.image.width, h = s.image.height;
  const auto covered = [&](const Image& im, int x, int y) {
    return im.at(x, y) != s.image.background;
  };
  const auto gl_covered = [&](int x, int y) { return gl.pixel(x, y) != glm::vec3(0.f); };
  for (Core core : {Core::Raycast, Core::Scanline}) {
    SCOPED_TRACE(core == Core::Raycast ? "raycast" : "scanline");
    const Image im = render_frame(ps, FrameOptions().with_core(core)).image;
    int checked = 0, worst = 0, off = 0, bad = 0;
    for (int y = 1; y + 1 < h; ++y)
      for (int x = 1; x + 1 < w; ++x) {
        bool inside = true;
        for (int dy = -1; dy <= 1 && inside; ++dy)
          for (int dx = -1; dx <= 1 && inside; ++dx)
            inside = covered(im, x + dx, y + dy) && gl_covered(x + dx, y + dy);
        if (!inside) continue;
        ++checked;
        for (int c = 0; c < 3; ++c) {
          const int d = std::abs(code(im.at(x, y)[c]) - int(std::lround(gl.pixel(x, y)[c] * 255)));
          worst = std::max(worst, d);
          if (d > 1) ++bad;
          if (d > 1 && off++ < 3)
            ADD_FAILURE() << "pixel " << x << ", " << y << " channel " << c << ": "
                          << code(im.at(x, y)[c]) << " against llvmpipe's "
                          << std::lround(gl.pixel(x, y)[c] * 255);
        }
      }
    std::printf("llvmpipe %s: %d interior pixels (%d channels off), largest difference %d/255\n",
                shading, checked, bad, worst);
    EXPECT_GT(checked, 350000);  // the bunny fills much of the frame
    EXPECT_LE(worst, 1);
  }
}
#endif

TEST(Llvmpipe, PhongMatchesItOnARealMeshAt1080p) {
#ifdef SHADELAB_HAVE_OSMESA
  hold_against_llvmpipe("phong", "phong");
#else
  GTEST_SKIP() << "built without OSMesa (libosmesa6-dev): no llvmpipe to hold the cores to";
#endif
}

TEST(Llvmpipe, GouraudMatchesItWhereGlDoesNotClamp) {
#ifdef SHADELAB_HAVE_OSMESA
  hold_against_llvmpipe("gouraud", "blinn");
#else
  GTEST_SKIP() << "built without OSMesa (libosmesa6-dev): no llvmpipe to hold the cores to";
#endif
}

// Shadows against llvmpipe's: scenes/shadows.toml (the teapot over a plane, a point light that
// casts shadows, a fill that does not) drawn by GL with its own cube map of distances (six
// passes, a GLSL lookup: bench/llvmpipe.cpp) and by the scanline core with its depth maps, both
// at 2048² a face. Each shares nothing with the other's map, projection or lookup. Of the
// interior pixels both cover, those the shadow darkens (by more than 8 codes against the
// unshadowed frame) are at least 10,000, and GL darkens all but 1 % of them too; everywhere
// the two images are within 1 code but for at most 1 % of the pixels (the shadow's edge, where
// the two maps' texels fall differently).
TEST(Llvmpipe, ShadowsFromItsOwnCubeMapMatchTheScanlineCores) {
#ifdef SHADELAB_HAVE_OSMESA
  const SceneFile file = load_scene(test::source_dir() / "scenes/shadows.toml");
  const Scene& s = file.scene;
  const PreparedScene ps = prepare(file);
  bench::Llvmpipe::set_threads(2);
  const bench::Llvmpipe gl(ps, ShadingMode::Phong, s.image.width, s.image.height, 2048);
  const Image shadowed = render_frame(ps, FrameOptions().with_core(Core::Scanline)).image;
  SceneFile unlit = file;
  for (LightDesc& l : unlit.scene.lights) l.shadows = false;
  const Image plain = render_frame(prepare(unlit), FrameOptions().with_core(Core::Scanline)).image;
  const int w = s.image.width, h = s.image.height;
  const auto covered = [&](int x, int y) {
    return shadowed.at(x, y) != s.image.background && gl.pixel(x, y) != glm::vec3(0.f);
  };
  const auto gl_code = [&](int x, int y, int c) { return int(std::lround(gl.pixel(x, y)[c] * 255)); };
  int checked = 0, apart = 0, dark = 0, gl_dark = 0;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      bool inside = true;
      for (int dy = -1; dy <= 1 && inside; ++dy)
        for (int dx = -1; dx <= 1 && inside; ++dx) inside = covered(x + dx, y + dy);
      if (!inside) continue;
      ++checked;
      int d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(code(shadowed.at(x, y)[c]) - gl_code(x, y, c)));
      apart += d > 1;
      if (code(plain.at(x, y)[0]) - code(shadowed.at(x, y)[0]) > 8) {
        ++dark;
        gl_dark += code(plain.at(x, y)[0]) - gl_code(x, y, 0) > 8;
      }
    }
  std::printf("llvmpipe shadows: %d interior pixels, %d more than 1 code apart; %d in the "
              "scanline core's shadow, %d of them in GL's\n", checked, apart, dark, gl_dark);
  EXPECT_GT(dark, 10000);
  EXPECT_GE(gl_dark, dark - dark / 100);
  EXPECT_LE(apart, checked / 100);
#else
  GTEST_SKIP() << "built without OSMesa (libosmesa6-dev): no llvmpipe to hold the cores to";
#endif
}

}  // namespace
}  // namespace shadelab
