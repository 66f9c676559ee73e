// The scene format: defaults, every key read, and errors that say file:line:column and what.
#include <gtest/gtest.h>

#include "shadelab/error.h"
#include "shadelab/scene.h"
#include "util.h"

namespace shadelab {
namespace {

TEST(Scene, EmptySceneHasTheDocumentedDefaults) {
  const SceneFile s = test::scene_from_toml("");
  EXPECT_EQ(s.scene.image.width, 1280);
  EXPECT_EQ(s.scene.image.height, 720);
  EXPECT_EQ(s.render.core, Core::Raycast);
  EXPECT_EQ(s.render.shading, ShadingMode::Phong);
  EXPECT_EQ(s.render.specular, SpecularModel::Phong);
  EXPECT_TRUE(s.render.two_sided);
  EXPECT_EQ(s.render.spp, 1);
  EXPECT_EQ(s.scene.camera.eye, glm::dvec3(0, 1, 5));
  EXPECT_EQ(s.scene.camera.fov_y_deg, 40.0);
  EXPECT_EQ(s.scene.ambient, glm::vec3(0.1f));
}

TEST(Scene, KeysAreRead) {
  const SceneFile s = test::scene_from_toml(R"(
ambient = [0.2, 0.3, 0.4]
[camera]
eye = [1, 2, 3]
look_at = [0, 1, 0]
up = [0, 0, 1]
fov_y = 55.5
near = 0.01
[image]
width = 64
height = 32
background = [0.5, 0, 1]
[render]
core = "raycast"
shading = "gouraud"
specular = "blinn"
two_sided = false
spp = 9
threads = 3
[materials.a]
ka = [0.1, 0.2, 0.3]
ns = 0
[[lights]]
type = "directional"
direction = [0, -2, 0]
[[lights]]
position = [1, 1, 1]
attenuation = [1, 0.5, 0.25]
[[objects]]
shape = "torus"
major = 2
minor = 0.5
segments = 12
sides = 6
material = "a"
normals = "exact"
translate = [1, 0, 0]
rotate = [0, 90, 0]
scale = [1, 2, 3]
)");
  EXPECT_EQ(s.scene.ambient, glm::vec3(0.2f, 0.3f, 0.4f));
  EXPECT_EQ(s.scene.camera.up, glm::dvec3(0, 0, 1));
  EXPECT_EQ(s.scene.camera.near, 0.01);
  EXPECT_EQ(s.scene.image.width, 64);
  EXPECT_EQ(s.render.shading, ShadingMode::Gouraud);
  EXPECT_EQ(s.render.specular, SpecularModel::Blinn);
  EXPECT_FALSE(s.render.two_sided);
  EXPECT_EQ(s.render.spp, 9);
  EXPECT_EQ(s.render.threads, 3);
  ASSERT_EQ(s.scene.materials.size(), 1u);
  EXPECT_EQ(s.scene.materials[0].ka, glm::vec3(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(s.scene.materials[0].ns, 0.f);
  ASSERT_EQ(s.scene.lights.size(), 2u);
  EXPECT_TRUE(s.scene.lights[0].directional);
  EXPECT_FALSE(s.scene.lights[1].directional);
  EXPECT_EQ(s.scene.lights[1].attenuation, glm::vec3(1, 0.5f, 0.25f));
  ASSERT_EQ(s.scene.objects.size(), 1u);
  EXPECT_EQ(s.scene.objects[0].mesh.triangle_count(), 2u * 12 * 6);
  EXPECT_EQ(s.scene.objects[0].material, 0);
  EXPECT_EQ(s.scene.objects[0].normals, NormalSource::Exact);
  EXPECT_EQ(s.scene.objects[0].transform.scale, glm::dvec3(1, 2, 3));
}

// A code point that toml++ 3.3.0's whitespace table leaves out, where a value must end, reached
// its TOML_UNREACHABLE (undefined behaviour; UBSan stops the sanitizer build's run of this test
// without the fix in scene.cpp): each is a located syntax error, one from each range it misses.
TEST(Scene, CodePointsTomlsWhitespaceTableMissesAreSyntaxErrors) {
  for (const char* cp : {"\u00e9", "\u021d", "\u0499", "\u2c5e", "\u2fff", "\u3001", "\u3057",
                         "\ufb26", "\ufefe"}) {
    SCOPED_TRACE(cp);
    const std::string e = test::parse_error(std::string("fov = 0") + cp + "\n");
    EXPECT_EQ(e.rfind("test.toml:1:8: ", 0), 0u) << e;
    const std::string k = test::parse_error(std::string("0") + cp + "A");
    EXPECT_EQ(k.rfind("test.toml:1:2: ", 0), 0u) << k;
  }
}

TEST(Scene, ErrorsSayWhereAndWhat) {
  // A syntax error: shadelab's location, then toml++'s own words (not asserted: its text).
  const std::string syntax = test::parse_error("ambient = [0.1, 0.1");
  EXPECT_EQ(syntax.rfind("test.toml:1:20: ", 0), 0u) << syntax;
  EXPECT_EQ(syntax.find('\n'), std::string::npos) << syntax;
  EXPECT_EQ(test::parse_error("[[lights]]\nintensity = [1, 1, 1]\n[[lights]]\nintensty = [1, 1, 1]\n"),
            "test.toml:4:1: lights[1]: unknown key 'intensty' (did you mean 'intensity'?)");
  EXPECT_EQ(test::parse_error("[[lights]]\nintensity = [1, -1, 1]\n"),
            "test.toml:2:13: lights[0].intensity must be ≥ 0");
  EXPECT_EQ(test::parse_error("[materials.m]\nns = -1\n"),
            "test.toml:2:6: materials.m.ns must be ≥ 0 (and at most 1e6)");
  EXPECT_EQ(test::parse_error("[camera]\nfov_y = 180\n"),
            "test.toml:2:9: camera: fov_y must lie in (0, 180) degrees");
  EXPECT_EQ(test::parse_error("[camera]\nfov_y = 0\n"),
            "test.toml:2:9: camera: fov_y must lie in (0, 180) degrees");
  EXPECT_EQ(test::parse_error("[camera]\nup = [0, 0, 0]\n"),
            "test.toml:2:6: camera: up must not be zero");
  EXPECT_EQ(test::parse_error("[camera]\neye = [0, 5, 0]\nlook_at = [0, 0, 0]\n"),
            "test.toml:3:11: camera: up must not be parallel to the view direction");
  EXPECT_EQ(test::parse_error("[camera]\neye = [1, 2, 3]\nlook_at = [1, 2, 3]\n"),
            "test.toml:3:11: camera: eye and look_at must differ");
  EXPECT_EQ(test::parse_error("[image]\nwidth = 0\n"),
            "test.toml:2:9: image.width must be an integer from 1 to 16384");
  EXPECT_EQ(test::parse_error("[image]\nheight = 16385\n"),
            "test.toml:2:10: image.height must be an integer from 1 to 16384");
  EXPECT_EQ(test::parse_error("[image]\nwidth = 10.5\n"),
            "test.toml:2:9: image.width must be an integer");
  EXPECT_EQ(test::parse_error("[render]\nspp = 3\n"),
            "test.toml:2:7: render.spp must be a perfect square from 1 to 256 (1, 4, 9, 16, …)");
  EXPECT_EQ(test::parse_error("[render]\nspp = 1024\n"),
            "test.toml:2:7: render.spp must be an integer from 1 to 256");
  EXPECT_EQ(test::parse_error("[render]\nshading = \"phog\"\n"),
            "test.toml:2:11: render.shading must be one of 'flat', 'gouraud' or 'phong', not "
            "'phog' (did you mean 'phong'?)");
  EXPECT_EQ(
      test::parse_error("[materials.clay]\n[[objects]]\nshape = \"cube\"\nmaterial = \"cly\"\n"),
      "test.toml:4:12: objects[0].material names an unknown material 'cly' (did you mean 'clay'?)");
  EXPECT_EQ(test::parse_error("[[objects]]\nshape = \"sphere\"\nradius = 0\n"),
            "test.toml:3:10: objects[0].radius must be > 0");
  EXPECT_EQ(test::parse_error("[[objects]]\nshape = \"cube\"\nradius = 1\n"),
            "test.toml:3:1: objects[0]: unknown key 'radius'");
  EXPECT_EQ(test::parse_error("[[objects]]\nscale = 2\n"),
            "test.toml: objects[0] needs 'mesh' or 'shape'");
  EXPECT_EQ(
      test::parse_error("[[objects]]\nshape = \"terrain\"\nnormals = \"exact\"\n"),
      "test.toml:3:11: objects[0].normals = \"exact\": the terrain has no exact surface normal");
  EXPECT_EQ(test::parse_error("[[objects]]\nshape = \"cube\"\nscale = [1, 0, 1]\n"),
            "test.toml:3:9: objects[0].scale must not be zero");
  EXPECT_EQ(test::parse_error("[[lights]]\ntype = \"directional\"\ndirection = [0, 0, 0]\n"),
            "test.toml:3:13: lights[0].direction must not be zero");
  EXPECT_EQ(test::parse_error("[[lights]]\nattenuation = [0, 0, 0]\n"),
            "test.toml:2:15: lights[0].attenuation must be ≥ 0 with at least one coefficient > 0");
  EXPECT_EQ(test::parse_error("camera = 3\n"), "test.toml:1:10: camera must be a table");
  EXPECT_EQ(test::parse_error("bogus = 1\n"), "test.toml:1:1: unknown key 'bogus'");
  EXPECT_EQ(test::parse_error("[[objects]]\nshape = \"sphere\"\nstacks = 100000\nslices = 100000\n"),
            "test.toml:4:10: objects[0].slices asks for 2e+10 triangles, more than the 6.71e+07 a "
            "shape may have");
}

TEST(Scene, MeshErrorsSayWhichObjectAndWhereInTheMesh) {
  test::TempDir dir;
  dir.write("bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  try {
    parse_scene("[[objects]]\nmesh = \"bad.off\"\n", "s.toml", dir.path());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "s.toml:2:8: objects[0].mesh: " + (dir / "bad.off").string() +
                  ":6: face 0: index 7 out of range (the mesh has 3 vertices)");
  }
}

TEST(Scene, DefaultSceneIsTheTeapotOnAPlaneWithTwoLights) {
  const SceneFile s = default_scene();
  ASSERT_EQ(s.scene.objects.size(), 2u);
  EXPECT_EQ(s.scene.objects[0].label, "objects[0] (teapot)");
  EXPECT_EQ(s.scene.objects[1].label, "objects[1] (plane)");
  EXPECT_EQ(s.scene.lights.size(), 2u);
  // The compiled-in text is scenes/default.toml.
  const SceneFile file = load_scene(test::source_dir() / "scenes/default.toml");
  EXPECT_EQ(file.scene.triangle_count(), s.scene.triangle_count());
}

TEST(Scene, EveryExampleSceneLoads) {
  for (const auto& e : std::filesystem::directory_iterator(test::source_dir() / "scenes")) {
    if (e.path().extension() != ".toml") continue;
    EXPECT_NO_THROW(load_scene(e.path())) << e.path();
  }
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The README's example scene is a scene: its ```toml block parses (from scenes/, where its mesh
// path points) into the objects, material and light it shows.
TEST(Scene, TheReadmesExampleIsAValidScene) {
  const std::string readme = test::read_bytes(std::string(SHADELAB_SOURCE_DIR) + "/README.md");
  const std::size_t open = readme.find("```toml\n");
  ASSERT_NE(open, std::string::npos);
  const std::size_t close = readme.find("```", open + 8);
  ASSERT_NE(close, std::string::npos);
  const SceneFile s = parse_scene(readme.substr(open + 8, close - open - 8), "README.md",
                              std::string(SHADELAB_SOURCE_DIR) + "/scenes");
  ASSERT_EQ(s.scene.objects.size(), 1u);
  EXPECT_GT(s.scene.objects[0].mesh.triangle_count(), 60000u);  // the bunny
  ASSERT_EQ(s.scene.material_names, std::vector<std::string>{"gold"});
  EXPECT_EQ(s.scene.objects[0].material, 0);
  ASSERT_EQ(s.scene.lights.size(), 1u);
  EXPECT_FALSE(s.scene.lights[0].directional);
}

}  // namespace
}  // namespace shadelab
