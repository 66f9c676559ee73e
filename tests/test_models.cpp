// Real assets as their authors meant them: a model file rendered as the scene (framed, lit by
// the rig), the author's normals by default, the file's materials, base-colour textures.
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "shadelab/camera.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "shadelab/texture.h"
#include "util.h"

namespace shadelab {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A cube [−1, 1]³ as an OBJ with one normal a face (its hard edges authored), and a grey
// material without ambient or specular.
std::string box_obj(bool with_normals) {
  std::string s = "mtllib box.mtl\nusemtl grey\n";
  for (const char* v : {"-1 -1 1", "1 -1 1", "1 1 1", "-1 1 1", "-1 -1 -1", "1 -1 -1", "1 1 -1",
                        "-1 1 -1"})
    s += fmt::format("v {}\n", v);
  for (const char* n : {"0 0 1", "0 0 -1", "1 0 0", "-1 0 0", "0 1 0", "0 -1 0"})
    s += fmt::format("vn {}\n", n);
  const int faces[6][4] = {{1, 2, 3, 4}, {6, 5, 8, 7}, {2, 6, 7, 3},
                           {5, 1, 4, 8}, {4, 3, 7, 8}, {5, 6, 2, 1}};
  for (int f = 0; f < 6; ++f) {
    s += "f";
    for (int v : faces[f])
      s += with_normals ? fmt::format(" {}//{}", v, f + 1) : fmt::format(" {}", v);
    s += "\n";
  }
  return s;
}
const char* const kGreyMtl = "newmtl grey\nKa 0 0 0\nKd 0.5 0.5 0.5\nKs 0 0 0\nNs 1\n";

TEST(Model, AModelFileIsFramedFromTheDocumentedDirection) {
  test::TempDir dir;
  // The box moved to [1, 3]³: centre (2, 2, 2), the sphere round its box of radius √3.
  std::string moved = box_obj(false);
  for (const char* v : {"-1 -1 1", "1 -1 1", "1 1 1", "-1 1 1", "-1 -1 -1", "1 -1 -1", "1 1 -1",
                        "-1 1 -1"}) {
    double x, y, z;
    std::sscanf(v, "%lf %lf %lf", &x, &y, &z);
    const std::size_t at = moved.find(fmt::format("v {}\n", v));
    moved.replace(at, std::strlen(v) + 3, fmt::format("v {} {} {}\n", x + 2, y + 2, z + 2));
  }
  dir.write("box.mtl", kGreyMtl);
  const Scene s = model_scene(dir.write("box.obj", moved));
  const CameraDesc& c = s.camera;
  EXPECT_EQ(c.look_at, glm::dvec3(2.0));
  // 1280×720 at fov_y 40°: the vertical field is the narrower; distance √3 / sin 20°.
  const double distance = std::sqrt(3.0) / std::sin(20.0 * kPi / 180.0);
  EXPECT_NEAR(glm::length(c.eye - c.look_at), distance, 1e-12);
  const glm::dvec3 direction = glm::normalize(glm::dvec3(0.4, 0.3, 1.0));
  EXPECT_NEAR(glm::length(glm::normalize(c.eye - c.look_at) - direction), 0.0, 1e-12);
  EXPECT_TRUE(c.fit);
  // Every corner of the box projects inside the image.
  const CameraFrame frame = make_camera_frame(c, s.image.width, s.image.height, 0.01);
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 p(i & 1 ? 3 : 1, i & 2 ? 3 : 1, i & 4 ? 3 : 1);
    const glm::dvec3 d = p - c.eye;
    const double depth = glm::dot(d, glm::dvec3(frame.forward));
    const double x = glm::dot(d, glm::dvec3(frame.right)) / (depth * frame.tan_half_fov * frame.aspect);
    const double y = glm::dot(d, glm::dvec3(frame.up)) / (depth * frame.tan_half_fov);
    EXPECT_LT(std::abs(x), 1.0) << i;
    EXPECT_LT(std::abs(y), 1.0) << i;
  }
  // The rig: a key light and a fill, at the eye's distance from it.
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_GT(s.lights[0].intensity.x, s.lights[1].intensity.x);
  for (const LightDesc& l : s.lights)
    EXPECT_NEAR(glm::length(l.position - c.eye), distance, 1e-9 * distance);
}

TEST(Model, CameraFitKeepsTheEyesDirection) {
  // A cube of side 2 at (5, 0, 0) seen along +z: look_at its centre, the eye √3 / sin 20° away on
  // +z (the sphere round its bounding box has radius √3, the box's half-diagonal).
  const Scene s = test::scene_from_toml(
      "[camera]\nfit = true\neye = [0, 0, 10]\n[image]\nwidth = 400\nheight = 400\n"
      "[[objects]]\nshape = \"cube\"\nsize = 2\ntranslate = [5, 0, 0]\n");
  EXPECT_EQ(s.camera.look_at, glm::dvec3(5, 0, 0));
  const glm::dvec3 eye = s.camera.eye - glm::dvec3(5, 0, 0);
  EXPECT_NEAR(eye.x, 0.0, 1e-12);
  EXPECT_NEAR(eye.y, 0.0, 1e-12);
  EXPECT_NEAR(eye.z, std::sqrt(3.0) / std::sin(20.0 * kPi / 180.0), 1e-12);
  EXPECT_EQ(test::parse_error("[animation]\nframes = 3\n[camera]\nfit = true\n"
                              "[[camera.keys]]\nframe = 1\neye = [0, 0, 4]\n"),
            "test.toml:4:7: camera.fit cannot frame a camera that follows keys");
}

TEST(Model, TheCommandLineTakesAModelAsTheScene) {
  test::TempDir dir;
  dir.write("box.mtl", kGreyMtl);
  const auto model = dir.write("box.obj", box_obj(true));
  const auto out = dir / "box.png";
  const test::CliResult r = test::run_cli(fmt::format("render {} -q --width 64 --height 48 -o {}",
                                                      model.string(), out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image image = read_image(out.string());
  std::size_t lit = 0;
  for (const glm::vec3& p : image.pixels) lit += p.x > 0.05f;
  EXPECT_GT(lit, image.pixels.size() / 10);  // framed: the box fills much of the image
  const test::CliResult info = test::run_cli(fmt::format("info {}", model.string()));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("(fitted to the bounds)"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("normals from the file"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("lights     2"), std::string::npos) << info.out;
  const test::CliResult sweep = test::run_cli(fmt::format("sweep {} -q", model.string()));
  EXPECT_EQ(sweep.exit_code, 2);
  EXPECT_NE(sweep.err.find("a model file has none"), std::string::npos) << sweep.err;
}

// The box lit head-on by a directional light, Gouraud, no ambient: with its authored normals
// (the default, "auto") the front face is kd · N·L = 0.5 everywhere; averaged, each corner's
// normal is (±1, ±1, 1)/√3 and the face is 0.5/√3.
TEST(Model, AuthoredNormalsAreTheDefault) {
  test::TempDir dir;
  dir.write("box.mtl", kGreyMtl);
  dir.write("box.obj", box_obj(true));
  dir.write("plain.obj", box_obj(false));
  const std::string lit =
      "ambient = [0, 0, 0]\n[camera]\neye = [0, 0, 6]\n[image]\nwidth = 64\nheight = 64\n"
      "[render]\nshading = \"gouraud\"\n[[lights]]\ntype = \"directional\"\n"
      "direction = [0, 0, -1]\n";
  const auto centre = [&](const std::string& object) {
    const Scene s = test::scene_from_toml(lit + "[[objects]]\n" + object, dir.path());
    const Image im = test::render_raycast(s);
    return im.at(32, 32);
  };
  EXPECT_NEAR(centre("mesh = \"box.obj\"\n").x, 0.5f, 1e-6f);
  EXPECT_NEAR(centre("mesh = \"box.obj\"\nnormals = \"average\"\n").x, 0.5f / std::sqrt(3.f),
              1e-6f);
  // A file without normals is averaged by default.
  EXPECT_NEAR(centre("mesh = \"plain.obj\"\n").x, 0.5f / std::sqrt(3.f), 1e-6f);
  const Scene s = test::scene_from_toml(lit + "[[objects]]\nmesh = \"box.obj\"\n", dir.path());
  EXPECT_EQ(s.objects[0].normals, NormalSource::File);
}

// Two quads of two materials sharing an edge, Gouraud: each face's corners on the shared edge are
// lit with its own material, so no colour crosses the edge (it did: a vertex took the material
// of the first face at it).
TEST(Model, GouraudVerticesAreLitPerMaterial) {
  test::TempDir dir;
  dir.write("two.mtl",
            "newmtl red\nKa 0 0 0\nKd 1 0 0\nKs 0 0 0\nnewmtl blue\nKa 0 0 0\nKd 0 0 1\nKs 0 0 0\n");
  dir.write("two.obj",
            "mtllib two.mtl\nv -1 -1 0\nv 0 -1 0\nv 0 1 0\nv -1 1 0\nv 1 -1 0\nv 1 1 0\n"
            "usemtl red\nf 1 2 3 4\nusemtl blue\nf 2 5 6 3\n");
  for (const char* core : {"raycast", "scanline"}) {
    Scene s = test::scene_from_toml(
        fmt::format("ambient = [0, 0, 0]\n[camera]\neye = [0, 0, 3]\n[image]\nwidth = 64\n"
                    "height = 64\n[render]\nshading = \"gouraud\"\ncore = \"{}\"\n"
                    "[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n"
                    "[[objects]]\nmesh = \"two.obj\"\n",
                    core),
        dir.path());
    const Image im = render_frame(prepare(s), FrameOptions{s.render.core}).image;
    for (int y = 20; y < 44; ++y) {
      EXPECT_EQ(im.at(30, y).z, 0.f) << core << " y " << y;  // red, just left of the edge
      EXPECT_GT(im.at(30, y).x, 0.9f) << core << " y " << y;
      EXPECT_EQ(im.at(33, y).x, 0.f) << core << " y " << y;  // blue, just right of it
      EXPECT_GT(im.at(33, y).z, 0.9f) << core << " y " << y;
    }
  }
}

// A 2×2 texture of four colours, written as a PNG (8-bit sRGB), and what shadelab decodes it to.
Image four_colours(const test::TempDir& dir, const std::string& name) {
  Image t(2, 2);
  t.pixels = {glm::vec3(0.9f, 0.1f, 0.1f), glm::vec3(0.1f, 0.8f, 0.2f),
              glm::vec3(0.2f, 0.3f, 0.9f), glm::vec3(0.7f, 0.7f, 0.1f)};
  write_image(t, (dir.path() / name).string());
  return read_image((dir.path() / name).string());
}

// A unit quad in z = 0, u along x and v along y, its material textured (map_Kd).
void textured_quad(const test::TempDir& dir) {
  dir.write("quad.mtl", "newmtl tex\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nmap_Kd four.png\n");
  dir.write("quad.obj",
            "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
            "vt 0 1\nusemtl tex\nf 1/1 2/2 3/3 4/4\n");
}

const char* const kHeadOn =
    "ambient = [0, 0, 0]\n[image]\nwidth = 64\nheight = 64\n[camera]\neye = [0, 0, 2]\n"
    "fov_y = 60\n[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n";

// Bilinear between texel centres, v up (row 0 is the image's top), repeating.
TEST(Texture, SamplesBilinearlyBetweenTexelCentresAndRepeats) {
  Texture t;
  t.width = 2, t.height = 2;
  t.texels = {glm::vec3(1, 0, 0), glm::vec3(0, 1, 0), glm::vec3(0, 0, 1), glm::vec3(1, 1, 1)};
  EXPECT_EQ(t.sample(0.25f, 0.75f), glm::vec3(1, 0, 0));  // texel (0, 0), the top left
  EXPECT_EQ(t.sample(0.75f, 0.75f), glm::vec3(0, 1, 0));
  EXPECT_EQ(t.sample(0.25f, 0.25f), glm::vec3(0, 0, 1));  // the bottom left
  EXPECT_EQ(t.sample(0.5f, 0.75f), glm::vec3(0.5f, 0.5f, 0));  // halfway along the top row
  EXPECT_EQ(t.sample(0.f, 0.75f), glm::vec3(0.5f, 0.5f, 0));   // the edge blends with the far side
  EXPECT_EQ(t.sample(1.25f, -0.25f), t.sample(0.25f, 0.75f));  // repeat
  EXPECT_EQ(t.sample(0.5f, 0.5f), glm::vec3(0.5f, 0.5f, 0.5f));
}

// Lit head-on with no ambient or specular, every pixel of the quad is the texture at the
// pixel centre's texture coordinates (u, v) = ((x + 1)/2, (y + 1)/2), in every mode and core.
TEST(Texture, TheTexelReplacesTheDiffuseColourInEveryModeAndCore) {
  test::TempDir dir;
  four_colours(dir, "four.png");
  textured_quad(dir);
  for (const char* shading : {"flat", "gouraud", "phong"})
    for (const char* core : {"raycast", "scanline"}) {
      SCOPED_TRACE(fmt::format("{} {}", shading, core));
      const Scene s = test::scene_from_toml(
          fmt::format("{}[render]\nshading = \"{}\"\ncore = \"{}\"\n[[objects]]\n"
                      "mesh = \"quad.obj\"\n",
                      kHeadOn, shading, core),
          dir.path());
      const PreparedScene ps = prepare(s);
      ASSERT_EQ(ps.textures.size(), 1u);
      const Texture& texture = *ps.textures[0];
      const Image im = render_frame(ps, FrameOptions{s.render.core}).image;
      // The image spans ±2·tan 30° at the quad's depth.
      const double extent = 2.0 * std::tan(30.0 * kPi / 180.0);
      int checked = 0;
      for (int y = 0; y < 64; y += 3)
        for (int x = 0; x < 64; x += 3) {
          const double qx = ((x + 0.5) / 32.0 - 1.0) * extent, qy = (1.0 - (y + 0.5) / 32.0) * extent;
          if (std::abs(qx) > 0.97 || std::abs(qy) > 0.97) continue;
          const glm::vec3 want = texture.sample(float((qx + 1) / 2), float((qy + 1) / 2));
          EXPECT_LT(glm::length(im.at(x, y) - want), 1e-4f) << x << ", " << y;
          ++checked;
        }
      EXPECT_GT(checked, 200);
    }
}

}  // namespace
}  // namespace shadelab
