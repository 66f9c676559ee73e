// Frame sequences: morphs, the camera's keys, the frames' files, refit against rebuild.
#include <gtest/gtest.h>

#include <filesystem>

#include <fmt/format.h>

#include "scene/animation.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "util.h"

namespace shadelab {
namespace {

const char* const kLit =
    "[image]\nwidth = 96\nheight = 64\n[camera]\neye = [0.5, 1.5, 4]\n"
    "[[lights]]\nposition = [-2, 3, 4]\n";

std::string sphere_morph(int frames, const std::string& target, const std::string& extra = "") {
  return fmt::format("{}[animation]\nframes = {}\n[[objects]]\nshape = \"sphere\"\nstacks = 8\n"
                     "slices = 16\nmorph_to = {}\n{}",
                     kLit, frames, target, extra);
}

TEST(Animation, EasingAndFrameTimes) {
  EXPECT_EQ(eased(Ease::Linear, 0.25), 0.25);
  EXPECT_EQ(eased(Ease::Smoothstep, 0.0), 0.0);
  EXPECT_EQ(eased(Ease::Smoothstep, 0.25), 0.15625);  // 3/16 − 2/64
  EXPECT_EQ(eased(Ease::Smoothstep, 0.5), 0.5);
  EXPECT_EQ(eased(Ease::Smoothstep, 1.0), 1.0);
  Scene s = test::scene_from_toml(sphere_morph(5, "{ shape = \"sphere\", radius = 2, stacks = 8, "
                                                  "slices = 16 }")).scene;
  EXPECT_EQ(frame_time(s, 0), 0.0);
  EXPECT_EQ(frame_time(s, 1), 0.25);
  EXPECT_EQ(frame_time(s, 4), 1.0);
}

// Radius 1 → 2 linearly: frame i of 5 is the sphere of radius 1 + i/4, vertex by vertex; the
// first frame is the first mesh exactly and the last the target exactly.
TEST(Animation, AMorphBlendsTheVerticesAndEndsOnEachMeshExactly) {
  const Scene s = test::scene_from_toml(
      sphere_morph(5, "{ shape = \"sphere\", radius = 2, stacks = 8, slices = 16 }")).scene;
  const Scene big = test::scene_from_toml(
      std::string(kLit) + "[[objects]]\nshape = \"sphere\"\nradius = 2\nstacks = 8\nslices = 16\n").scene;
  const Mesh& first = s.objects[0].mesh;
  EXPECT_EQ(scene_at_frame(s, 0).objects[0].mesh.positions, first.positions);
  EXPECT_EQ(scene_at_frame(s, 4).objects[0].mesh.positions, big.objects[0].mesh.positions);
  const Mesh mid = scene_at_frame(s, 1).objects[0].mesh;
  for (std::size_t i = 0; i < mid.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(mid.positions[i][k], 1.25f * first.positions[i][k], 1e-6);
  EXPECT_EQ(mid.triangles, first.triangles);
  EXPECT_TRUE(scene_at_frame(s, 2).objects[0].morph_to.empty());
  // The last frame renders as the target does, pixel for pixel.
  const Image a = test::render_raycast({scene_at_frame(s, 4), {}});
  const Image b = test::render_raycast({big, {}});
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  for (std::size_t i = 0; i < a.pixels.size(); ++i) ASSERT_EQ(a.pixels[i], b.pixels[i]) << i;
}

TEST(Animation, AMorphToADifferentMeshIsRefusedNamingTheDifference) {
  EXPECT_EQ(test::parse_error(sphere_morph(3, "{ shape = \"sphere\", stacks = 9, slices = 16 }")),
            "test.toml:14:12: objects[0].morph_to: has 130 vertices, the object 114: a morph needs "
            "the same vertices and triangles");
  EXPECT_EQ(test::parse_error(sphere_morph(3, "{ shape = \"sphere\", stacks = 8, slices = 16 }",
                               "normals = \"exact\"\n")),
            "test.toml:15:11: objects[0].normals = \"exact\" cannot follow a morph: its surface "
            "changes (the normals are averaged every frame)");
  EXPECT_EQ(test::parse_error(std::string(kLit) + "[[objects]]\nshape = \"cube\"\nease = \"smoothstep\"\n"),
            "test.toml:10:8: objects[0].ease needs morph_to");
  // Two OFF files of four vertices whose triangles differ.
  test::TempDir dir;
  dir.write("a.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  dir.write("b.off", "OFF\n4 2 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n3 0 1 3\n3 1 2 3\n");
  const auto scene = dir.write("s.toml", "[animation]\nframes = 2\n[[objects]]\nmesh = "
                                         "\"a.off\"\nmorph_to = \"b.off\"\n");
  try {
    load_scene(scene);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              scene.string() + ":5:12: objects[0].morph_to: triangle 0 is (0, 1, 3), the "
                               "object's (0, 1, 2): a morph needs the same vertices and "
                               "triangles");
  }
}

// Each of eye and look_at follows its own keys, linearly, held beyond them.
TEST(Animation, TheCameraFollowsItsKeys) {
  const Scene s = test::scene_from_toml(
      "[animation]\nframes = 11\n[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n"
      "[[camera.keys]]\nframe = 2\neye = [0, 0, 4]\n[[camera.keys]]\nframe = 6\neye = [4, 0, 0]\n"
      "look_at = [0, 1, 0]\n[[objects]]\nshape = \"cube\"\n").scene;
  EXPECT_EQ(camera_at(s, 0).eye, glm::dvec3(0, 0, 4));  // before the first key: held
  EXPECT_EQ(camera_at(s, 4).eye, glm::dvec3(2, 0, 2));  // halfway from frame 2 to 6
  EXPECT_EQ(camera_at(s, 10).eye, glm::dvec3(4, 0, 0));
  EXPECT_EQ(camera_at(s, 0).look_at, glm::dvec3(0, 1, 0));  // its one key, at every frame
  EXPECT_EQ(test::parse_error("[animation]\nframes = 4\n[camera]\n[[camera.keys]]\nframe = 4\n"
                  "eye = [1, 2, 3]\n"),
            "test.toml:5:9: camera.keys[0].frame must be an integer from 0 to 3");
  EXPECT_EQ(test::parse_error("[animation]\nframes = 4\n[camera]\n[[camera.keys]]\nframe = 2\n"
                  "eye = [1, 2, 3]\n[[camera.keys]]\nframe = 1\neye = [1, 2, 4]\n"),
            "test.toml:8:9: camera.keys[1].frame must come after the previous key's 2");
  EXPECT_EQ(test::parse_error("[animation]\nframes = 4\n[camera]\nlook_at = [0, 0, 0]\n[[camera.keys]]\n"
                  "frame = 3\neye = [0, 0, 0]\n"),
            "test.toml:5:1: camera.keys put the camera where it cannot be at frame 0: eye and "
            "look_at must differ");
}

TEST(Animation, FrameFileNamesAndRanges) {
  EXPECT_EQ(frame_file("f_%04d.png", 7), "f_0007.png");
  EXPECT_EQ(frame_file("f%d.png", 12), "f12.png");
  EXPECT_EQ(frame_file("100%%_%02d.png", 3), "100%_03.png");
  EXPECT_THROW(has_frame_field("a_%3d.png", "-o"), InputError);  // a width needs its 0
  EXPECT_THROW(has_frame_field("a_%s.png", "-o"), InputError);
  EXPECT_THROW(has_frame_field("a_%d_%d.png", "-o"), InputError);
  EXPECT_FALSE(has_frame_field("plain.png", "-o"));
  const FrameRange r = parse_frame_range("3:5", 10);
  EXPECT_EQ(r.first, 3);
  EXPECT_EQ(r.count(), 3);
  EXPECT_EQ(parse_frame_range("9", 10).count(), 1);
  EXPECT_THROW(parse_frame_range("5:3", 10), InputError);
  EXPECT_THROW(parse_frame_range("0:10", 10), InputError);
  EXPECT_THROW(parse_frame_range("x", 10), InputError);
}

// `render` writes each frame it is asked for, and only those; the refitted BVH gives the images
// a rebuilt one gives.
TEST(Animation, RenderWritesTheFramesAndRefitMatchesRebuild) {
  test::TempDir dir;
  const auto scene = dir.write(
      "m.toml", sphere_morph(6, "{ shape = \"sphere\", radius = 1.6, stacks = 8, slices = 16 }",
                             "ease = \"smoothstep\"\n") +
                    "[[camera.keys]]\nframe = 5\neye = [2, 1, 3]\n");
  for (const char* update : {"refit", "rebuild"}) {
    const test::CliResult r = test::run_cli(fmt::format(
        "render {} -q --bvh-update {} --frames 1:4 -o {}", scene.string(), update,
        (dir / fmt::format("{}_%02d.png", update)).string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  for (int f = 0; f < 6; ++f) {
    const bool asked = f >= 1 && f <= 4;
    EXPECT_EQ(std::filesystem::exists(dir / fmt::format("refit_{:02d}.png", f)), asked) << f;
    if (asked) {
      EXPECT_EQ(test::read_bytes(dir / fmt::format("refit_{:02d}.png", f)),
                test::read_bytes(dir / fmt::format("rebuild_{:02d}.png", f)))
          << f;
    }
  }
  // Frames move: the first and the last differ.
  EXPECT_NE(test::read_bytes(dir / "refit_01.png"), test::read_bytes(dir / "refit_04.png"));
  const test::CliResult plain =
      test::run_cli(fmt::format("render {} -q -o {}", scene.string(), (dir / "x.png").string()));
  EXPECT_EQ(plain.exit_code, 2);
  EXPECT_EQ(plain.err, fmt::format("shadelab: error: -o {}: 6 frames need a frame number in the "
                                   "name, e.g. frame_%04d.png\n",
                                   (dir / "x.png").string()));
  const test::CliResult beyond = test::run_cli(fmt::format(
      "render {} -q --frames 2:9 -o {}", scene.string(), (dir / "y_%d.png").string()));
  EXPECT_EQ(beyond.exit_code, 2);
  EXPECT_EQ(beyond.err, "shadelab: error: --frames 2:9: the scene has frames 0 to 5\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "y_2.png"));
  // One frame of the sequence, compared between the cores.
  const test::CliResult compare =
      test::run_cli(fmt::format("compare {} -q --frame 3", scene.string()));
  EXPECT_EQ(compare.exit_code, 0) << compare.err;
  // The reference core has no true surface for a blend.
  const test::CliResult reference = test::run_cli(fmt::format(
      "render {} -q --core reference --frames 2 -o {}", scene.string(),
      (dir / "r.png").string()));
  EXPECT_EQ(reference.exit_code, 2) << reference.err;
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// A morph's target may be any shape an object may be, the cube among them: a cube growing from
// size 1 to 3 ends on the cube of size 3, vertex by vertex.
TEST(Animation, AMorphTargetIsAnyShapeAnObjectCanBe) {
  const Scene s = test::scene_from_toml(
      std::string(kLit) +
      "[animation]\nframes = 3\n[[objects]]\nshape = \"cube\"\nmorph_to = { shape = \"cube\", "
      "size = 3 }\n").scene;
  const Scene big = test::scene_from_toml(std::string(kLit) + "[[objects]]\nshape = \"cube\"\nsize = 3\n").scene;
  EXPECT_EQ(scene_at_frame(s, 2).objects[0].mesh.positions, big.objects[0].mesh.positions);
  for (const std::string& shape : shape_names()) {
    if (shape == "curve") continue;  // its control points are needed: a shape of its own
    const std::string toml = std::string(kLit) + fmt::format(
        "[animation]\nframes = 2\n[[objects]]\nshape = \"{0}\"\nmorph_to = {{ shape = \"{0}\" }}\n",
        shape);
    EXPECT_NO_THROW(test::scene_from_toml(toml)) << shape;
  }
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// info on an animated scene lists its frames, its morphing objects and its camera's keys; on a
// still, that it is one.
TEST(Animation, InfoListsTheFramesMorphsAndCameraKeys) {
  test::TempDir dir;
  const auto scene = dir.write(
      "a.toml", sphere_morph(5, "{ shape = \"sphere\", radius = 2, stacks = 8, slices = 16 }",
                             "ease = \"smoothstep\"\n[[camera.keys]]\nframe = 0\neye = [0, 1, 4]\n"
                             "[[camera.keys]]\nframe = 4\neye = [2, 1, 4]\nlook_at = [0, 0.5, 0]\n"));
  const test::CliResult r = test::run_cli("info " + scene.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* line :
       {"animation  5 frames (0 to 4) at 24 fps, 0.208 s\n",
        "  morph    objects[0] (sphere): to 114 vertices, smoothstep\n",
        "  camera   key at frame 0: eye (0, 1, 4)\n",
        "  camera   key at frame 4: eye (2, 1, 4), look_at (0, 0.5, 0)\n"})
    EXPECT_NE(r.out.find(line), std::string::npos) << line << r.out;
  EXPECT_NE(test::run_cli("info").out.find("animation  none (a still)\n"), std::string::npos);
}

}  // namespace
}  // namespace shadelab
