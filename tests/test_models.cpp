// Real assets as their authors meant them: a model file rendered as the scene (framed, lit by
// the rig), the author's normals by default, the file's materials, base-colour textures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shadelab/camera.h"
#include "shadelab/compare.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/mesh.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "shadelab/shapes.h"
#include "shadelab/texture.h"
#include "shading/shading.h"
#include "tile/hits.h"
#include "util.h"

namespace shadelab {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A cube [−1, 1]³ as an OBJ with one normal a face (its hard edges authored), and a grey
// material without ambient or specular.
std::string box_obj(bool with_normals) {
  std::string s = "mtllib box.mtl\nusemtl grey\n";
  for (const char* v :
       {"-1 -1 1", "1 -1 1", "1 1 1", "-1 1 1", "-1 -1 -1", "1 -1 -1", "1 1 -1", "-1 1 -1"})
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

Image four_colours(const test::TempDir& dir, const std::string& name);
using test::gltf_quad;

TEST(Model, AModelFileIsFramedFromTheDocumentedDirection) {
  test::TempDir dir;
  // The box moved to [1, 3]³: centre (2, 2, 2), the sphere round its box of radius √3.
  std::string moved = box_obj(false);
  for (const char* v :
       {"-1 -1 1", "1 -1 1", "1 1 1", "-1 1 1", "-1 -1 -1", "1 -1 -1", "1 1 -1", "-1 1 -1"}) {
    double x, y, z;
    std::sscanf(v, "%lf %lf %lf", &x, &y, &z);
    const std::size_t at = moved.find(fmt::format("v {}\n", v));
    moved.replace(at, std::strlen(v) + 3, fmt::format("v {} {} {}\n", x + 2, y + 2, z + 2));
  }
  dir.write("box.mtl", kGreyMtl);
  const Scene s = model_scene(dir.write("box.obj", moved));
  const CameraDesc& c = s.camera;
  EXPECT_EQ(c.look_at, glm::dvec3(2.0));
  // 1280×720 at fov_y 40°: the vertical field is the narrower; a sphere 5 % larger than the
  // bounds' just fits it: distance 1.05 √3 / sin 20°.
  const double distance = 1.05 * std::sqrt(3.0) / std::sin(20.0 * kPi / 180.0);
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
    const double x =
        glm::dot(d, glm::dvec3(frame.right)) / (depth * frame.tan_half_fov * frame.aspect);
    const double y = glm::dot(d, glm::dvec3(frame.up)) / (depth * frame.tan_half_fov);
    EXPECT_LT(std::abs(x), 1.0) << i;
    EXPECT_LT(std::abs(y), 1.0) << i;
  }
  // The rig: a key light and a fill, at the eye's distance from the centre; the ambient light and
  // the background a model gets (the box's grey, Kd 0.5, metered: the rig's times √(0.8 / 0.5)).
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_GT(s.lights[0].intensity.x, s.lights[1].intensity.x);
  for (const LightDesc& l : s.lights)
    EXPECT_NEAR(glm::length(l.position - c.look_at), distance, 1e-9 * distance);
  EXPECT_NEAR(s.ambient.x, kModelAmbient * std::sqrt(1.6), 1e-6);
  EXPECT_EQ(s.ambient.x, s.ambient.z);
  EXPECT_EQ(encode_srgb8(s.image.background.x), 51);  // sRGB 0.2: code 51 of 255
  EXPECT_EQ(s.image.background.x, s.image.background.z);
}

// The look's numbers as docs/cli.md states them, read back from what `info` prints and from a
// rendered image, not from the constants that set them: the key light at the eye's distance
// from the centre along −1.2 right + 1 up + 0.5 back of the camera's frame, intensity 1.1; the
// fill along right − 0.1 up + 0.5 back, 0.14; ambient 0.03 — each times √(0.8 / 0.5) for this
// box, whose grey (Kd 0.5) is metered against the default material's 0.8; the background
// sRGB 0.2 (linear ((0.2 + 0.055) / 1.055)^2.4, as a corner pixel of the image is); the shadow
// maps 2048² a face with bias 1 + 1·tan θ texels and no filter.
TEST(Model, TheDocumentedLookIsWhatInfoAndTheImageSay) {
  test::TempDir dir;
  dir.write("box.mtl", kGreyMtl);
  const std::string box = dir.write("box.obj", box_obj(false)).string();
  const test::CliResult info = test::run_cli("info " + box + " --shadows");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto line = [&](const std::string& start) {
    const std::size_t at = info.out.find("\n" + start);
    EXPECT_NE(at, std::string::npos) << start << "\n" << info.out;
    return at == std::string::npos ? std::string() : info.out.substr(at + 1, info.out.find('\n', at + 1) - at - 1);
  };
  glm::dvec3 eye, look_at;
  ASSERT_EQ(std::sscanf(line("camera").c_str(), "camera     eye (%lf, %lf, %lf) → look_at (%lf, %lf, %lf)",
                        &eye.x, &eye.y, &eye.z, &look_at.x, &look_at.y, &look_at.z), 6)
      << line("camera");
  const glm::dvec3 back = glm::normalize(eye - look_at);
  const glm::dvec3 right = glm::normalize(glm::cross(glm::dvec3(0, 1, 0), back));
  const glm::dvec3 up = glm::cross(back, right);
  const double distance = glm::length(eye - look_at);
  struct Light {
    glm::dvec3 along;
    double intensity;
  };
  const double metered = std::sqrt(0.8 / 0.5);
  const Light want[2] = {{-1.2 * right + 1.0 * up + 0.5 * back, 1.1 * metered},
                         {right - 0.1 * up + 0.5 * back, 0.14 * metered}};
  for (int i = 0; i < 2; ++i) {
    glm::dvec3 p, k;
    ASSERT_EQ(std::sscanf(line(fmt::format("  [{}] point at", i)).c_str(),
                          "  [%*d] point at (%lf, %lf, %lf), intensity (%lf, %lf, %lf)", &p.x, &p.y,
                          &p.z, &k.x, &k.y, &k.z),
              6);
    const glm::dvec3 at = look_at + distance * glm::normalize(want[i].along);
    EXPECT_LT(glm::length(p - at), 2e-5 * distance) << i;  // info prints 6 digits
    EXPECT_LT(glm::length(k - glm::dvec3(want[i].intensity)), 1e-5) << i;  // 6 digits
  }
  EXPECT_EQ(line("lights"), "lights     2; ambient (0.03794733, 0.03794733, 0.03794733); the rig "
                            "metered ×1.26 for the model's albedo");
  EXPECT_EQ(line("shadows"),
            "shadows    the scanline core's maps 2048² texels a face, bias 1 + 1 tan θ texels, filter none");
  const double background = std::pow((0.2 + 0.055) / 1.055, 2.4);
  double printed[3];
  ASSERT_EQ(std::sscanf(line("image").substr(line("image").find("background")).c_str(),
                        "background (%lf, %lf, %lf) linear", &printed[0], &printed[1], &printed[2]),
            3);
  for (double v : printed) EXPECT_NEAR(v, background, 1e-6);
  const std::string exr = (dir / "box.exr").string();
  const test::CliResult r = test::run_cli("render " + box + " -q --width 64 --height 36 -o " + exr);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image im = read_image(exr);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(im.at(0, 0)[c], background, 1e-7);
}

TEST(Model, CameraFitKeepsTheEyesDirection) {
  // A cube of side 2 at (5, 0, 0) seen along +z: look_at its centre, the eye √3 / sin 20° away on
  // +z (the sphere round its bounding box has radius √3, the box's half-diagonal).
  const Scene s = test::scene_from_toml(
      "[camera]\nfit = true\neye = [0, 0, 10]\n[image]\nwidth = 400\nheight = 400\n"
      "[[objects]]\nshape = \"cube\"\nsize = 2\ntranslate = [5, 0, 0]\n").scene;
  EXPECT_EQ(s.camera.look_at, glm::dvec3(5, 0, 0));
  const glm::dvec3 eye = s.camera.eye - glm::dvec3(5, 0, 0);
  EXPECT_NEAR(eye.x, 0.0, 1e-12);
  EXPECT_NEAR(eye.y, 0.0, 1e-12);
  EXPECT_NEAR(eye.z, 1.05 * std::sqrt(3.0) / std::sin(20.0 * kPi / 180.0), 1e-12);
  EXPECT_EQ(test::parse_error("[animation]\nframes = 3\n[camera]\nfit = true\n"
                              "[[camera.keys]]\nframe = 1\neye = [0, 0, 4]\n"),
            "test.toml:4:7: camera.fit cannot frame a camera that follows keys");
}

// The box as an OFF, an ASCII PLY and an ASCII STL file, from the OBJ's vertices and faces.
void box_files(const test::TempDir& dir) {
  const char* v[8] = {"-1 -1 1",  "1 -1 1",  "1 1 1",  "-1 1 1",
                      "-1 -1 -1", "1 -1 -1", "1 1 -1", "-1 1 -1"};
  const int faces[6][4] = {{1, 2, 3, 4}, {6, 5, 8, 7}, {2, 6, 7, 3},
                           {5, 1, 4, 8}, {4, 3, 7, 8}, {5, 6, 2, 1}};
  std::string off = "OFF\n8 6 0\n",
              ply =
                  "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\n"
                  "property float y\nproperty float z\nelement face 6\nproperty list uchar int "
                  "vertex_indices\n"
                  "end_header\n",
              stl = "solid box\n";
  for (const char* p : v) off += fmt::format("{}\n", p), ply += fmt::format("{}\n", p);
  for (const auto& f : faces) {
    off += fmt::format("4 {} {} {} {}\n", f[0] - 1, f[1] - 1, f[2] - 1, f[3] - 1);
    ply += fmt::format("4 {} {} {} {}\n", f[0] - 1, f[1] - 1, f[2] - 1, f[3] - 1);
    for (int k = 0; k < 2; ++k) {
      const int a = f[0], b = f[k + 1], c = f[k + 2];
      stl += fmt::format(
          "facet normal 0 0 0\nouter loop\nvertex {}\nvertex {}\nvertex {}\nendloop\nendfacet\n",
          v[a - 1], v[b - 1], v[c - 1]);
    }
  }
  dir.write("box.off", off);
  dir.write("box.ply", ply);
  dir.write("box.stl", stl + "endsolid box\n");
}

TEST(Model, TheCommandLineTakesAModelAsTheScene) {
  test::TempDir dir;
  dir.write("box.mtl", kGreyMtl);
  const auto model = dir.write("box.obj", box_obj(true));
  box_files(dir);
  four_colours(dir, "four.png");
  dir.write("quad.glb",
            gltf_quad({{"metallicFactor", 0.0}}, test::read_bytes(dir.path() / "four.png"), true));
  for (const char* file : {"box.obj", "box.off", "box.ply", "box.stl", "quad.glb"}) {
    SCOPED_TRACE(file);
    const auto out = dir / (std::string(file) + ".png");
    const test::CliResult r = test::run_cli(fmt::format("render {} -q --width 64 --height 48 -o {}",
                                                        (dir / file).string(), out.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Image image = read_image(out.string());
    std::size_t lit = 0;
    for (const glm::vec3& p : image.pixels) lit += p.x + p.y + p.z > 0.15f;
    EXPECT_GT(lit, image.pixels.size() / 10);  // framed: the model fills much of the image
    EXPECT_LT(lit, image.pixels.size());       // and all of it is in the image
  }
  const test::CliResult info = test::run_cli(fmt::format("info {}", model.string()));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("(fitted to the bounds)"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("normals averaged (the notes' rule), crease 60° (auto: the file's "
                          "normals are its faces' own)"),
            std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("lights     2"), std::string::npos) << info.out;
  const test::CliResult sweep = test::run_cli(fmt::format("sweep {} -q", model.string()));
  EXPECT_EQ(sweep.exit_code, 2);
  EXPECT_NE(sweep.err.find("a model file has none"), std::string::npos) << sweep.err;
}

// The box lit head-on by a directional light, Gouraud, no ambient: its authored normals are its
// faces' own, which the default ("auto") averages within a 60° crease, so the box keeps its hard
// edges and the front face is kd · N·L = 0.5 everywhere; averaged without a crease, each
// corner's normal is (±1, ±1, 1)/√3 and the face is 0.5/√3.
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
    const SceneFile s = test::scene_from_toml(lit + "[[objects]]\n" + object, dir.path());
    const Image im = test::render_raycast(s);
    return im.at(32, 32);
  };
  EXPECT_NEAR(centre("mesh = \"box.obj\"\n").x, 0.5f, 1e-6f);
  EXPECT_NEAR(centre("mesh = \"box.obj\"\nnormals = \"average\"\n").x, 0.5f / std::sqrt(3.f),
              1e-6f);
  // A file without normals is averaged by default within a 75° crease: the box's 90° edges
  // stay sharp (its corner lit as its face), unless the crease is opened to 180°.
  EXPECT_NEAR(centre("mesh = \"plain.obj\"\n").x, 0.5f, 1e-6f);
  EXPECT_NEAR(centre("mesh = \"plain.obj\"\ncrease_angle = 180\n").x, 0.5f / std::sqrt(3.f), 1e-6f);
  const Scene s = test::scene_from_toml(lit + "[[objects]]\nmesh = \"box.obj\"\n", dir.path()).scene;
  EXPECT_EQ(s.objects[0].normals, NormalSource::Average);
  EXPECT_EQ(s.objects[0].crease_deg, 60.0);
}

// Two quads of two materials sharing an edge, Gouraud: each face's corners on the shared edge are
// lit with its own material, so no colour crosses the edge (it did: a vertex took the material
// of the first face at it).
TEST(Model, GouraudVerticesAreLitPerMaterial) {
  test::TempDir dir;
  dir.write(
      "two.mtl",
      "newmtl red\nKa 0 0 0\nKd 1 0 0\nKs 0 0 0\nnewmtl blue\nKa 0 0 0\nKd 0 0 1\nKs 0 0 0\n");
  dir.write("two.obj",
            "mtllib two.mtl\nv -1 -1 0\nv 0 -1 0\nv 0 1 0\nv -1 1 0\nv 1 -1 0\nv 1 1 0\n"
            "usemtl red\nf 1 2 3 4\nusemtl blue\nf 2 5 6 3\n");
  for (const char* core : {"raycast", "scanline"}) {
    SceneFile s = test::scene_from_toml(
        fmt::format("ambient = [0, 0, 0]\n[camera]\neye = [0, 0, 3]\n[image]\nwidth = 64\n"
                    "height = 64\n[render]\nshading = \"gouraud\"\ncore = \"{}\"\n"
                    "[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n"
                    "[[objects]]\nmesh = \"two.obj\"\n",
                    core),
        dir.path());
    const Image im = render_frame(prepare(s), FrameOptions().with_core(s.render.core)).image;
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
  t.pixels = {glm::vec3(0.9f, 0.1f, 0.1f), glm::vec3(0.1f, 0.8f, 0.2f), glm::vec3(0.2f, 0.3f, 0.9f),
              glm::vec3(0.7f, 0.7f, 0.1f)};
  write_image(t, (dir.path() / name).string());
  return read_image((dir.path() / name).string());
}

// A unit quad in z = 0, u along x and v along y, its material textured (map_Kd).
void textured_quad(const test::TempDir& dir) {
  dir.write("quad.mtl", "newmtl tex\nKa 0.3 0.3 0.3\nKd 0.5 0.5 0.5\nKs 0 0 0\nmap_Kd four.png\n");
  dir.write("quad.obj",
            "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
            "vt 0 1\nusemtl tex\nf 1/1 2/2 3/3 4/4\n");
}

const char* const kHeadOn =
    "ambient = [0.2, 0.2, 0.2]\n[image]\nwidth = 64\nheight = 64\n[camera]\neye = [0, 0, 2]\n"
    "fov_y = 60\n[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n";

// Bilinear between texel centres, v up (row 0 is the image's top), repeating.
TEST(Texture, SamplesBilinearlyBetweenTexelCentresAndRepeats) {
  const Texture t = Texture::from_linear(
      2, 2, {glm::vec3(1, 0, 0), glm::vec3(0, 1, 0), glm::vec3(0, 0, 1), glm::vec3(1, 1, 1)});
  EXPECT_EQ(t.sample(0.25f, 0.75f), glm::vec3(1, 0, 0));  // texel (0, 0), the top left
  EXPECT_EQ(t.sample(0.75f, 0.75f), glm::vec3(0, 1, 0));
  EXPECT_EQ(t.sample(0.25f, 0.25f), glm::vec3(0, 0, 1));       // the bottom left
  EXPECT_EQ(t.sample(0.5f, 0.75f), glm::vec3(0.5f, 0.5f, 0));  // halfway along the top row
  EXPECT_EQ(t.sample(0.f, 0.75f), glm::vec3(0.5f, 0.5f, 0));   // the edge blends with the far side
  EXPECT_EQ(t.sample(1.25f, -0.25f), t.sample(0.25f, 0.75f));  // repeat
  EXPECT_EQ(t.sample(0.5f, 0.5f), glm::vec3(0.5f, 0.5f, 0.5f));
}

// Lit head-on (N·L = 1) under ambient 0.2 with no specular, every pixel of the quad is the model
// with ka = kd = texel — 0.2·texel + texel, whatever the MTL's Ka and Kd — at the pixel centre's
// texture coordinates (u, v) = ((x + 1)/2, (y + 1)/2), in every mode and core.
TEST(Texture, TheTexelReplacesTheDiffuseColourInEveryModeAndCore) {
  test::TempDir dir;
  four_colours(dir, "four.png");
  textured_quad(dir);
  for (const char* shading : {"flat", "gouraud", "phong"})
    for (const char* core : {"raycast", "scanline"}) {
      SCOPED_TRACE(fmt::format("{} {}", shading, core));
      const SceneFile s = test::scene_from_toml(
          fmt::format("{}[render]\nshading = \"{}\"\ncore = \"{}\"\n[[objects]]\n"
                      "mesh = \"quad.obj\"\n",
                      kHeadOn, shading, core),
          dir.path());
      const PreparedScene ps = prepare(s);
      ASSERT_EQ(ps.textures.size(), 1u);
      const Texture& texture = *ps.textures[0];
      const Image im = render_frame(ps, FrameOptions().with_core(s.render.core)).image;
      // The image spans ±2·tan 30° at the quad's depth.
      const double extent = 2.0 * std::tan(30.0 * kPi / 180.0);
      int checked = 0;
      for (int y = 0; y < 64; y += 3)
        for (int x = 0; x < 64; x += 3) {
          const double qx = ((x + 0.5) / 32.0 - 1.0) * extent,
                       qy = (1.0 - (y + 0.5) / 32.0) * extent;
          if (std::abs(qx) > 0.97 || std::abs(qy) > 0.97) continue;
          const glm::vec3 want = 1.2f * texture.sample(float((qx + 1) / 2), float((qy + 1) / 2));
          EXPECT_LT(glm::length(im.at(x, y) - want), 1e-4f) << x << ", " << y;
          ++checked;
        }
      EXPECT_GT(checked, 200);
    }
}


// glTF's metallic-roughness, as docs/scene-format.md maps it: base colour → ka and kd (times 1 − metallic),
// specular 4 % grey (dielectric) to the base colour (metal), n = 2/α² − 2 with α = roughness².
TEST(Model, GltfMaterialsMapToThePhongModel) {
  test::TempDir dir;
  dir.write("d.gltf", gltf_quad({{"baseColorFactor", {0.8, 0.2, 0.1, 1.0}},
                                 {"metallicFactor", 0.0},
                                 {"roughnessFactor", 0.5}},
                                "", false));
  const Mesh d = load_mesh(dir.path() / "d.gltf");
  ASSERT_FALSE(d.material_of.empty());
  const Material& m = d.materials.at(d.material_of[0]);
  EXPECT_EQ(m.kd, glm::vec3(0.8f, 0.2f, 0.1f));
  EXPECT_EQ(m.ka, m.kd);
  EXPECT_NEAR(m.ks.x, 0.04f, 1e-7f);
  EXPECT_NEAR(m.ns, 30.f, 1e-4f);                   // α = 0.25
  EXPECT_EQ(d.normals.size(), d.positions.size());  // the file's normals are kept

  dir.write("g.gltf", gltf_quad({{"baseColorFactor", {0.9, 0.6, 0.2, 1.0}},
                                 {"metallicFactor", 1.0},
                                 {"roughnessFactor", 1.0}},
                                "", false));
  const Mesh g = load_mesh(dir.path() / "g.gltf");
  const Material gold = g.materials.at(g.material_of.at(0));
  EXPECT_EQ(gold.kd, glm::vec3(0.f));
  EXPECT_EQ(gold.ks, glm::vec3(0.9f, 0.6f, 0.2f));
  EXPECT_EQ(gold.ns, 1.f);  // α = 1: n = 0, at least 1
}

// A GLB with its base-colour image embedded and a glTF naming it beside it: the same image as the
// OBJ's, the same way up (glTF's v points down the image: its top-left texel at the quad's top
// left).
TEST(Texture, GltfAndGlbTexturesRenderTheSameAsTheObjs) {
  test::TempDir dir;
  four_colours(dir, "four.png");
  textured_quad(dir);
  // The OBJ with the glTF material's specular: a white dielectric of roughness 1.
  dir.write("quad.mtl",
            "newmtl tex\nKa 1 1 1\nKd 1 1 1\nKs 0.04 0.04 0.04\nNs 1\nmap_Kd four.png\n");
  const std::string png = test::read_bytes(dir.path() / "four.png");
  const nlohmann::json white = {
      {"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}};
  dir.write("quad.glb", gltf_quad(white, png, true));
  dir.write("quad.gltf", gltf_quad(white, "four.png", false));
  const auto render = [&](const std::string& mesh) {
    const SceneFile s = test::scene_from_toml(
        fmt::format("{}[render]\nshading = \"gouraud\"\n[[objects]]\nmesh = \"{}\"\n", kHeadOn,
                    mesh),
        dir.path());
    return test::render_raycast(s);
  };
  const Image obj = render("quad.obj"), glb = render("quad.glb"), gltf = render("quad.gltf");
  double worst = 0;
  for (std::size_t i = 0; i < obj.pixels.size(); ++i) {
    worst = std::max<double>(worst, glm::length(glb.pixels[i] - obj.pixels[i]));
    worst = std::max<double>(worst, glm::length(gltf.pixels[i] - obj.pixels[i]));
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(glm::length(obj.at(16, 16) - obj.at(48, 48)), 0.3f);  // the texture shows
}

// The quad seen obliquely under a point light, Phong with specular: both cores agree as compare
// requires; interpolated in screen space (the notes' form) the texture swims, measurably.
TEST(Texture, BothCoresAgreeAndScreenSpaceInterpolationSwims) {
  test::TempDir dir;
  four_colours(dir, "four.png");
  textured_quad(dir);
  dir.write("quad.mtl", "newmtl tex\nKa 1 1 1\nKd 1 1 1\nKs 0.5 0.5 0.5\nNs 20\nmap_Kd four.png\n");
  for (const char* shading : {"flat", "gouraud", "phong"}) {
    SCOPED_TRACE(shading);
    const SceneFile s = test::scene_from_toml(
        fmt::format("[image]\nwidth = 160\nheight = 120\n[camera]\neye = [0.3, -2.2, 0.9]\n"
                    "[render]\nshading = \"{}\"\n[[lights]]\nposition = [1, -1, 2]\n"
                    "[[objects]]\nmesh = \"quad.obj\"\n",
                    shading),
        dir.path());
    const test::CoreComparison c = test::compare_cores(s);
    EXPECT_TRUE(c.passes()) << c.metrics.over_fraction;
    const test::CoreComparison screen = test::compare_cores(s, Interp::Screen);
    EXPECT_GT(compare_images(screen.scanline.image, c.scanline.image, 1.0 / 255.0).rmse, 0.01);
  }
}

// Found with the Assimp test set's spider.obj: files written on Windows name textures
// ".\\name.jpg".
TEST(Texture, ABackslashedTexturePathIsFound) {
  test::TempDir dir;
  four_colours(dir, "four.png");
  textured_quad(dir);
  dir.write("quad.mtl", "newmtl tex\nKd 1 1 1\nmap_Kd .\\four.png\n");
  const Mesh m = load_mesh(dir.path() / "quad.obj");
  ASSERT_EQ(m.textures.size(), 1u);
  EXPECT_TRUE(m.textures[0]);
}

// A texture that cannot be read is a warning naming the material and the file, once a file;
// the render goes on untextured (exit 0), info lists it, and --strict makes it exit 2. A
// missing material library is a warning too, and a scene's own material needs neither.
TEST(Texture, AMissingTextureOrMaterialLibraryIsAWarning) {
  test::TempDir dir;
  dir.write("quad.mtl",
            "newmtl tex\nKd 0.5 0.5 0.5\nmap_Kd four.png\nnewmtl also\nKd 0.5 0.5 0.5\n"
            "map_Kd four.png\nnewmtl bad\nKd 0.5 0.5 0.5\nmap_Kd bad.jpg\n");
  dir.write("bad.jpg", "not a JPEG at all");
  const auto obj = dir.write(
      "quad.obj",
      "mtllib quad.mtl\nmtllib gone.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\n"
      "vt 1 0\nvt 1 1\nusemtl tex\nf 1/1 2/2 3/3\nusemtl also\nf 1/1 3/3 4/3\nusemtl bad\n"
      "f 4/1 1/2 3/3\n");
  const std::string name = obj.string();
  const std::vector<std::string> want = {
      fmt::format("{}:2: its material library gone.mtl is missing: the model renders with the "
                  "default material",
                  name),
      fmt::format("{}: the texture of material 'tex': {}: no such file: the material renders "
                  "untextured",
                  name, (dir.path() / "four.png").string()),
      fmt::format("{}: the texture of material 'bad': {}: cannot be read: ", name,
                  (dir.path() / "bad.jpg").string())};
  const std::vector<std::string> got = load_mesh(obj).warnings;
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], want[0]);
  EXPECT_EQ(got[1], want[1]);
  // The image module's own reason, between what and where and what the render does.
  EXPECT_EQ(got[2].rfind(want[2], 0), 0u) << got[2];
  EXPECT_EQ(got[2].substr(got[2].size() - 33), ": the material renders untextured") << got[2];
  const auto out = dir / "q.png";
  const test::CliResult r = test::run_cli(fmt::format("render {} -o {}", name, out.string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::string printed;
  for (const std::string& w : got) printed += "shadelab: warning: " + w + "\n";
  EXPECT_EQ(r.err, printed);
  EXPECT_TRUE(std::filesystem::exists(out));
  const test::CliResult info = test::run_cli("info " + name);
  EXPECT_EQ(info.exit_code, 0);
  for (const std::string& w : got) EXPECT_NE(info.out.find(w), std::string::npos) << info.out;
  const test::CliResult strict =
      test::run_cli(fmt::format("render {} --strict -o {}", name, (dir / "s.png").string()));
  EXPECT_EQ(strict.exit_code, 2);
  EXPECT_NE(strict.err.find(fmt::format("shadelab: error: {}: 3 warnings (--strict", name)),
            std::string::npos)
      << strict.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "s.png"));
  // A scene that gives the object its own material reads none of the file's textures.
  const Scene s = test::scene_from_toml(
      "[materials.m]\nkd = [1, 1, 1]\n[[objects]]\nmesh = \"quad.obj\"\nmaterial = \"m\"\n",
      dir.path()).scene;
  ASSERT_EQ(s.warnings.size(), 1u);  // the library alone
  EXPECT_NE(s.warnings[0].find("gone.mtl"), std::string::npos);
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// Where point p projects in [−1, 1]² (x across, y up) through the camera `c` frames at w × h.
glm::dvec2 projected(const CameraDesc& c, int w, int h, const glm::dvec3& p) {
  const CameraFrame frame = make_camera_frame(c, w, h, 0.01);
  const glm::dvec3 d = p - c.eye;
  const double depth = glm::dot(d, glm::dvec3(frame.forward));
  return {glm::dot(d, glm::dvec3(frame.right)) / (depth * frame.tan_half_fov * frame.aspect),
          glm::dot(d, glm::dvec3(frame.up)) / (depth * frame.tan_half_fov)};
}

// The camera is fitted at the image's final size: at portrait, landscape and square sizes (and
// from every azimuth and up axis), the bounding sphere's extreme points along the image's axes
// project inside the frame, and in the narrower direction they touch its edge. The box of the
// first test, moved to [1, 3]³.
TEST(Model, AModelIsFramedAtTheFinalSizeFromEveryDirection) {
  test::TempDir dir;
  dir.write("box.mtl", kGreyMtl);
  box_files(dir);
  const Scene model = model_scene(dir / "box.off");
  const glm::dvec3 centre(0.0);
  const double radius = std::sqrt(3.0);
  for (const auto& [w, h] : {std::pair{480, 800}, std::pair{800, 480}, std::pair{300, 300}}) {
    for (const char* up : {"+y", "+z", "-x"}) {
      for (int azimuth = 0; azimuth < 360; azimuth += 45) {
        SCOPED_TRACE(fmt::format("{}×{}, up {}, azimuth {}", w, h, up, azimuth));
        Scene s = model;
        s.image.width = w, s.image.height = h;
        s.camera.up = up[1] == 'y' ? glm::dvec3(0, 1, 0)
                      : up[1] == 'z' ? glm::dvec3(0, 0, 1) : glm::dvec3(-1, 0, 0);
        s.camera.azimuth_deg = azimuth;
        frame_scene(s);
        const CameraDesc& c = s.camera;
        EXPECT_NEAR(glm::length(c.look_at - centre), 0.0, 1e-12);
        const CameraFrame frame = make_camera_frame(c, w, h, 0.01);
        // A sphere's tangent points seen from the eye along the image's right and up: how far
        // they reach across the image (1: its edge).
        const double d = glm::length(c.eye - centre);
        const glm::dvec3 back = glm::normalize(c.eye - centre);
        const auto reach = [&](double r) {
          const double t = r * std::sqrt(1 - r * r / (d * d));
          const glm::dvec3 towards = centre + back * (r * r / d);
          glm::dvec2 most(0.0);
          for (const double sign : {-1.0, 1.0}) {
            const glm::dvec2 px = projected(c, w, h, towards + sign * t * glm::dvec3(frame.right));
            const glm::dvec2 py = projected(c, w, h, towards + sign * t * glm::dvec3(frame.up));
            most = glm::max(most, glm::dvec2(std::abs(px.x), std::abs(py.y)));
          }
          return most;
        };
        // The sphere 5 % larger than the bounds' just fits the narrower field (the camera
        // frame is float); the bounds' own keeps off the edges by more than 4 %.
        const glm::dvec2 margin = reach(1.05 * radius), bounds = reach(radius);
        EXPECT_LE(std::max(margin.x, margin.y), 1.0 + 1e-6);
        EXPECT_NEAR(w <= h ? margin.x : margin.y, 1.0, 1e-6);
        EXPECT_LT(std::max(bounds.x, bounds.y), 0.96);
        // The camera's up is the model's, and the lights follow the eye: each at its distance
        // from the centre, on its side.
        EXPECT_GT(glm::dot(glm::dvec3(frame.up), c.up), 0.5);
        for (const LightDesc& l : s.lights) {
          EXPECT_NEAR(glm::length(l.position - c.look_at), d, 1e-9 * d);
          EXPECT_GT(glm::dot(l.position - c.look_at, c.eye - c.look_at), 0.0);
        }
      }
    }
  }
}

// A model's default look has contrast: of its own pixels' sRGB luminance codes, the 5th
// percentile is at most 90 and the 95th at least 200 (the shaded side dark, the lit side
// bright), in both triangle cores, for every model the suite holds (the textured globe through
// the rig's exposure, below).
TEST(Model, AModelsLookSpansDarkToBright) {
  const auto code = [](const glm::vec3& c) {  // the luminance's sRGB code, 0 to 255
    return double(encode_srgb8(0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z));
  };
  for (const char* model : {"bunny.off", "fandisk.off", "wuson.stl", "globe.obj"}) {
    Scene s = model_scene(test::source_dir() / "scenes/models" / model);
    s.image.width = 640, s.image.height = 360;
    frame_scene(s);
    for (const Core core : {Core::Raycast, Core::Scanline}) {
      SCOPED_TRACE(fmt::format("{} {}", model, name_of(core)));
      RenderOptions options;
      const PreparedScene ps = prepare(s, options);
      const Frame f = render_frame(ps, FrameOptions().with_core(core).with_prims(true));
      std::vector<double> codes;
      for (std::size_t i = 0; i < f.prims.size(); ++i)
        if (f.prims[i] != kMiss) codes.push_back(code(f.image.pixels[i]));
      ASSERT_GT(codes.size(), 10000u);
      std::sort(codes.begin(), codes.end());
      const double p5 = codes[codes.size() * 5 / 100], p95 = codes[codes.size() * 95 / 100];
      EXPECT_LE(p5, 90.0);
      EXPECT_GE(p95, 200.0);
    }
  }
}

// The rig is metered on the model's albedo: exactly 1 (the rig as it is) for a model of the
// default material, and for one whose MTL is lighter (kd 1); for the globe, whose texture's
// mean texel has a linear luminance of 0.3048 (decoded by PIL: a reader that shares nothing
// with shadelab's), √(0.8 / 0.3048) = 1.620; and its key, fill and ambient are the rig's times
// it. A grey material of kd 0.4 gets √2, one of kd 0.1 the cap, 2.
TEST(Model, TheRigIsMeteredOnTheModelsAlbedo) {
  for (const char* model : {"bunny.off", "fandisk.off", "wuson.stl"})
    EXPECT_EQ(rig_exposure(model_scene(test::source_dir() / "scenes/models" / model)), 1.0) << model;
  const Scene globe = model_scene(test::source_dir() / "scenes/models/globe.obj");
  const double e = rig_exposure(globe);
  EXPECT_NEAR(e, 1.620, 0.002);
  ASSERT_EQ(globe.lights.size(), 2u);
  EXPECT_FLOAT_EQ(globe.lights[0].intensity.x, float(kKeyLight * e));
  EXPECT_FLOAT_EQ(globe.lights[1].intensity.y, float(kFillLight * e));
  EXPECT_FLOAT_EQ(globe.ambient.z, float(kModelAmbient * e));
  // Its ground keeps the look it has under the rig as it is: its albedo times the exposure is
  // kGroundAlbedo.
  Scene grounded = globe;
  add_ground(grounded);
  frame_scene(grounded);
  ASSERT_TRUE(grounded.objects.back().ground);
  EXPECT_FLOAT_EQ(float(grounded.objects.back().mesh.materials[0].kd.x * e), kGroundAlbedo);
  const test::TempDir dir;
  const auto obj_with = [&](const std::string& name, const char* kd) {
    dir.write(name + ".mtl", fmt::format("newmtl m\nKd {0} {0} {0}\n", kd));
    return rig_exposure(model_scene(dir.write(
        name + ".obj", fmt::format("mtllib {}.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nusemtl m\n"
                                   "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
                                   name))));
  };
  EXPECT_EQ(obj_with("white", "1"), 1.0);
  EXPECT_NEAR(obj_with("grey", "0.4"), std::sqrt(2.0), 1e-6);
  EXPECT_EQ(obj_with("dark", "0.1"), kMaxRigExposure);
}

// The ground (--ground) fades into the background towards its edge: where its outline meets the
// background, the two sides of the outline differ by at most 10⁻⁴ (linear, on a background of
// 0.033; the ground's unfaded edge was 0.1 brighter), in both triangle cores and in Phong and
// Gouraud; near the model the ground is lit, brighter than the background, and its brightest
// is darker than the model's. Seen from above (elevation 35°), so that the far edge is in the picture.
TEST(Model, TheGroundFadesIntoTheBackgroundAtItsEdge) {
  Scene s = model_scene(test::source_dir() / "scenes/models/wuson.stl");
  s.image.width = 640, s.image.height = 360;
  s.camera.elevation_deg = 35.0;
  add_ground(s);
  frame_scene(s);
  const std::size_t model_triangles = s.objects[0].mesh.triangle_count();
  const float bg = s.image.background.y;
  const auto luminance = [](const glm::vec3& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; };
  for (const ShadingMode mode : {ShadingMode::Phong, ShadingMode::Gouraud})
    for (const Core core : {Core::Raycast, Core::Scanline}) {
      SCOPED_TRACE(fmt::format("{} {}", name_of(mode), name_of(core)));
      RenderOptions options;
      options.shading = mode;
      const PreparedScene ps = prepare(s, options);
      const Frame f = render_frame(ps, FrameOptions().with_core(core).with_prims(true));
      const int w = f.image.width, h = f.image.height;
      const auto at = [&](int x, int y) { return std::size_t(y) * std::size_t(w) + std::size_t(x); };
      const auto is_ground = [&](std::size_t i) { return f.prims[i] != kMiss && f.prims[i] >= model_triangles; };
      std::size_t outline = 0;
      float worst = 0.f;
      std::vector<float> ground, model;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const std::size_t i = at(x, y);
          const float l = luminance(f.image.pixels[i]);
          if (f.prims[i] == kMiss) continue;
          (is_ground(i) ? ground : model).push_back(l);
          if (!is_ground(i) || y == 0) continue;
          if (f.prims[at(x, y - 1)] != kMiss) continue;  // the outline: background above
          ++outline;
          worst = std::max(worst, std::abs(l - luminance(f.image.pixels[at(x, y - 1)])));
        }
      EXPECT_GT(outline, 300u);
      EXPECT_LE(worst, 1e-4f);
      ASSERT_GT(model.size(), 1000u);
      std::sort(ground.begin(), ground.end()), std::sort(model.begin(), model.end());
      EXPECT_GT(ground.back(), 3.f * bg);
      EXPECT_LT(ground[ground.size() * 99 / 100], model[model.size() * 95 / 100]);
    }
}

// A mesh file without normals is averaged within a 75° crease: a box OFF keeps its edges sharp
// in Phong (every corner's normal its own face's), and the bunny scan stays smooth (every
// vertex one normal, shared by all its corners); --crease 180 smooths the box's away too.
TEST(Model, AMeshWithoutNormalsKeepsACubesEdgesAndAScansSmoothness) {
  test::TempDir dir;
  box_files(dir);
  RenderOptions phong;
  phong.shading = ShadingMode::Phong;
  const auto corner_is_face = [](const PreparedScene& ps, std::size_t t, int j) {
    return glm::length(ps.cache.corner_normal[3 * t + j] - face_normal(ps, std::uint32_t(t))) < 1e-6f;
  };
  const PreparedScene box = prepare(model_scene(dir / "box.off"), phong);
  ASSERT_EQ(box.triangle_count(), 12u);
  for (std::size_t t = 0; t < 12; ++t)
    for (int j = 0; j < 3; ++j) EXPECT_TRUE(corner_is_face(box, t, j)) << t << " " << j;
  Scene smooth = model_scene(dir / "box.off");
  smooth.objects[0].crease_deg = 180.0;  // what --crease 180 sets (TheNormalsFlagsAreSaidByInfo)
  const PreparedScene blob = prepare(smooth, phong);
  for (std::size_t t = 0; t < 12; ++t)
    for (int j = 0; j < 3; ++j) EXPECT_FALSE(corner_is_face(blob, t, j)) << t << " " << j;

  const PreparedScene bunny =
      prepare(model_scene(test::source_dir() / "scenes/models/bunny.off"), phong);
  std::vector<glm::vec3> normal_of(bunny.positions.size(), glm::vec3(NAN));
  std::size_t split = 0;
  for (std::size_t t = 0; t < bunny.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j) {
      glm::vec3& n = normal_of[bunny.triangles[t][j]];
      const glm::vec3 c = bunny.cache.corner_normal[3 * t + j];
      if (std::isnan(n.x)) n = c;
      split += n != c;
    }
  EXPECT_EQ(split, 0u);
}

// --normals and --crease reach a model's object, and info says which normals it got and why.
TEST(Model, TheNormalsFlagsAreSaidByInfo) {
  test::TempDir dir;
  box_files(dir);
  const std::string box = (dir / "box.off").string();
  const std::pair<std::string, std::string> cases[] = {
      {"", "normals averaged (the notes' rule), crease 75° (auto: the file has no normals)"},
      {"--crease 30", "normals averaged (the notes' rule), crease 30° (auto: the file has no normals)"},
      {"--normals angle --crease 100", "normals averaged by angle, crease 100° (--normals angle)"},
      {"--normals average --crease 180", "normals averaged (the notes' rule) (--normals average)"},
  };
  for (const auto& [flags, said] : cases) {
    const test::CliResult r = test::run_cli(fmt::format("info {} {}", box, flags));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("; " + said + "\n"), std::string::npos) << flags << "\n" << r.out;
  }
  const test::CliResult file = test::run_cli(fmt::format("info {} --normals file", box));
  EXPECT_EQ(file.exit_code, 2);
  EXPECT_EQ(file.err, fmt::format("shadelab: error: {}: --normals file: objects[0] (box.off) has no "
                                  "normals in its file\n",
                                  box));
  const test::CliResult shapes = test::run_cli(fmt::format(
      "info {} --crease 30", (test::source_dir() / "scenes/teapot.toml").string()));
  EXPECT_EQ(shapes.exit_code, 2);
  EXPECT_NE(shapes.err.find("--crease set a mesh's normals, and the scene has none"),
            std::string::npos)
      << shapes.err;
}

// The command line's size and view reach the fitted camera: a model at 480×800 and at
// 800×480 touches no border of its image, seen from behind too, on the background asked for;
// and a camera that is not fitted refuses the view flags.
TEST(Model, TheViewFlagsTurnTheFittedCamera) {
  test::TempDir dir;
  dir.write("box.mtl", kGreyMtl);
  box_files(dir);
  for (const char* view : {"--width 48 --height 80", "--width 80 --height 48",
                           "--width 60 --height 60 --azimuth 180 --elevation -30 --up +z"}) {
    SCOPED_TRACE(view);
    const auto out = dir / "view.exr";
    const test::CliResult r = test::run_cli(fmt::format(
        "render {} -q {} --background 0.25,0.5,0.125 -o {}", (dir / "box.off").string(), view,
        out.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Image im = read_image(out.string());
    std::size_t border_lit = 0, lit = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        // --background is sRGB; the image holds its linear colour.
        const bool object = im.at(x, y) != glm::vec3(decode_srgb(0.25f), decode_srgb(0.5f),
                                                     decode_srgb(0.125f));
        lit += object;
        border_lit += object && (x == 0 || y == 0 || x == im.width - 1 || y == im.height - 1);
      }
    EXPECT_EQ(border_lit, 0u);
    EXPECT_GT(lit, im.pixels.size() / 8);
  }
  const test::CliResult info =
      test::run_cli(fmt::format("info {} --width 480 --height 800", (dir / "box.off").string()));
  const test::CliResult wide =
      test::run_cli(fmt::format("info {} --width 800 --height 480", (dir / "box.off").string()));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out, wide.out);  // the camera it prints is the one fitted at that size
  const test::CliResult refused = test::run_cli("render -q --azimuth 30 -o x.png");
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("--azimuth, --elevation and --up turn a fitted camera"),
            std::string::npos)
      << refused.err;
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// [camera] azimuth and elevation turn a fitted scene's camera as the flags do: azimuth 90,
// elevation 0 about +y puts the eye on +x of the centre; without fit they are refused.
TEST(Model, ASceneTurnsItsFittedCameraByAngles) {
  const Scene s = test::scene_from_toml(
      "[camera]\nfit = true\nazimuth = 90\nelevation = 0\n[image]\nwidth = 400\nheight = 400\n"
      "[[objects]]\nshape = \"cube\"\nsize = 2\ntranslate = [5, 0, 0]\n").scene;
  const glm::dvec3 eye = s.camera.eye - glm::dvec3(5, 0, 0);
  EXPECT_NEAR(eye.x, 1.05 * std::sqrt(3.0) / std::sin(20.0 * kPi / 180.0), 1e-12);
  EXPECT_NEAR(eye.y, 0.0, 1e-12);
  EXPECT_NEAR(eye.z, 0.0, 1e-12);
  EXPECT_EQ(test::parse_error("[camera]\nazimuth = 30\n"),
            "test.toml:2:11: camera.azimuth turns a fitted camera: needs fit = true");
  EXPECT_EQ(test::parse_error("[camera]\nfit = true\nelevation = 90\n"),
            "test.toml:3:13: camera.elevation must be from -89.9 to 89.9");
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// A sphere as an ASCII STL (facet normals, each its face's) and as an OBJ whose vn are its
// faces' own: normals = "auto" averages both, so Phong differs from flat across most of the
// object, and info says why. An OBJ with smooth vn keeps them.
TEST(Model, FaceNormalsFromTheFileAreAveraged) {
  AnalyticShape sphere;
  sphere.kind = AnalyticShape::Kind::Sphere;
  sphere.stacks = 12, sphere.slices = 24;
  const Mesh m = tessellate(sphere);
  std::string stl = "solid s\n", obj, smooth;
  for (const glm::vec3& p : m.positions) {
    obj += fmt::format("v {} {} {}\n", p.x, p.y, p.z);
    smooth += fmt::format("v {} {} {}\nvn {} {} {}\n", p.x, p.y, p.z, p.x, p.y, p.z);
  }
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const glm::uvec3 tri = m.triangles[t];
    const glm::vec3 a = m.positions[tri.x], b = m.positions[tri.y], c = m.positions[tri.z];
    const glm::vec3 n = glm::normalize(glm::cross(b - a, c - a));
    stl += fmt::format("facet normal {} {} {}\nouter loop\n", n.x, n.y, n.z);
    for (const glm::vec3& p : {a, b, c}) stl += fmt::format("vertex {} {} {}\n", p.x, p.y, p.z);
    stl += "endloop\nendfacet\n";
    obj += fmt::format("vn {} {} {}\nf {}//{} {}//{} {}//{}\n", n.x, n.y, n.z, tri.x + 1, t + 1,
                       tri.y + 1, t + 1, tri.z + 1, t + 1);
    smooth += fmt::format("f {0}//{0} {1}//{1} {2}//{2}\n", tri.x + 1, tri.y + 1, tri.z + 1);
  }
  test::TempDir dir;
  dir.write("s.stl", stl + "endsolid s\n");
  dir.write("flat.obj", obj);
  dir.write("smooth.obj", smooth);
  for (const char* file : {"s.stl", "flat.obj"}) {
    SCOPED_TRACE(file);
    const std::string path = (dir / file).string();
    Image im[2];
    for (int i = 0; i < 2; ++i) {
      const std::string out = (dir / fmt::format("{}.exr", i)).string();
      const test::CliResult r = test::run_cli(fmt::format(
          "render {} -q --width 96 --height 96 --shading {} -o {}", path, i ? "phong" : "flat", out));
      ASSERT_EQ(r.exit_code, 0) << r.err;
      im[i] = read_image(out);
    }
    std::size_t object = 0, differ = 0;
    const glm::vec3 background = im[0].pixels[0];  // a corner: the model keeps off the edges
    for (std::size_t p = 0; p < im[0].pixels.size(); ++p) {
      if (im[0].pixels[p] == background) continue;
      ++object;
      differ += glm::length(im[0].pixels[p] - im[1].pixels[p]) > 1.f / 255.f;
    }
    EXPECT_GT(object, 1800u);
    EXPECT_GT(differ, object / 2) << differ << " of " << object;
    const test::CliResult info = test::run_cli("info " + path);
    EXPECT_NE(info.out.find("normals averaged (the notes' rule), crease 60° (auto: "),
              std::string::npos)
        << info.out;
  }
  const test::CliResult info = test::run_cli("info " + (dir / "smooth.obj").string());
  EXPECT_NE(info.out.find("normals from the file"), std::string::npos) << info.out;
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// A real model the project did not make: Assimp's Wuson, an STL (facet normals only, with
// horns, legs and a tail that reach the bounds). At portrait, landscape and square sizes it
// touches no border; Phong differs from flat across most of it, since its normals are averaged.
TEST(Model, WusonIsFramedAtEverySizeAndSmoothInPhong) {
  test::TempDir dir;
  const std::string wuson = (test::source_dir() / "scenes/models/wuson.stl").string();
  for (const auto& [w, h] : {std::pair{480, 800}, std::pair{800, 480}, std::pair{300, 300}}) {
    SCOPED_TRACE(fmt::format("{}×{}", w, h));
    Image im[2];
    for (int i = 0; i < 2; ++i) {
      const std::string out = (dir / fmt::format("{}.exr", i)).string();
      const test::CliResult r = test::run_cli(
          fmt::format("render {} -q --width {} --height {} --shading {} -o {}", wuson, w, h,
                      i ? "phong" : "flat", out));
      ASSERT_EQ(r.exit_code, 0) << r.err;
      im[i] = read_image(out);
    }
    std::size_t object = 0, differ = 0, border = 0;
    // A model's background: sRGB 0.2 grey (model_scene).
    const glm::vec3 background(float(std::pow((kModelBackgroundSrgb + 0.055) / 1.055, 2.4)));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const glm::vec3 flat = im[0].at(x, y), phong = im[1].at(x, y);
        if (flat == background && phong == background) continue;
        ++object;
        border += x == 0 || y == 0 || x == w - 1 || y == h - 1;
        differ += glm::length(flat - phong) > 1.f / 255.f;
      }
    EXPECT_EQ(border, 0u);
    EXPECT_GT(object, std::size_t(w) * h / 25);
    EXPECT_GT(differ, object / 2) << differ << " of " << object;
  }
}

}  // namespace
}  // namespace shadelab
