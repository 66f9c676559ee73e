// Hostile input ends cleanly: a count the file cannot hold, a flood of warnings, names a reader
// took for something else, numbers beyond a float, scenes too large or too small for float
// arithmetic, images that are not numbers. Each case is one a user met, with the result it must
// give (a located refusal, a capped warning, a correct image).
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "shadelab/compare.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"
#include "shadelab/names.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "util.h"

namespace shadelab {
namespace {

const char* const kPlyTriangle =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\n";
const char* const kPlyBody =
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
    "3 0 1 2\n";

std::string ply_error(const std::string& text) {
  try {
    detail::read_ply(text, "m.ply");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// An element of no properties takes no bytes, so no file size bounds its count: the reader
// looped once an instance (2⁶⁴ − 1 of them: for ever). Refused at its header line.
TEST(Ply, AnElementOfNoPropertiesIsRefusedAtItsHeaderLine) {
  const auto started = std::chrono::steady_clock::now();
  EXPECT_EQ(ply_error(std::string(kPlyTriangle) + "element junk 18446744073709551615\n" + kPlyBody),
            "m.ply:7: element junk declares 18446744073709551615 instances but no properties");
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(5));
  // None of them is nothing to read.
  EXPECT_EQ(ply_error(std::string(kPlyTriangle) + "element junk 0\n" + kPlyBody), "(no error)");
}

// A warning quotes the start of the line it skips: cut on a character, never inside one.
TEST(Ply, AWarningQuotesWholeCharacters) {
  // 23 bytes of ASCII, then "é" (2 bytes) across the 24-byte cut.
  const std::string line = std::string(23, 'a') + "\xC3\xA9" + "tail";
  const Mesh m = detail::read_ply(std::string(kPlyTriangle) + line + "\n" + kPlyBody, "m.ply");
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_EQ(m.warnings[0],
            "m.ply:7: '" + std::string(23, 'a') + "…' is not a PLY header line: skipped");
}

// A million lines of one defect cost ten warnings and a count, in a moment, whatever the reader.
TEST(Warnings, OneKindIsCappedWithACount) {
  constexpr int kLines = 200000;
  std::string header = kPlyTriangle;
  for (int i = 0; i < kLines; ++i) header += "junk\n";
  const auto started = std::chrono::steady_clock::now();
  const Mesh ply = detail::read_ply(header + kPlyBody, "m.ply");
  ASSERT_EQ(ply.warnings.size(), 11u);
  EXPECT_EQ(ply.warnings[0], "m.ply:7: 'junk' is not a PLY header line: skipped");
  EXPECT_EQ(ply.warnings[10],
            fmt::format("m.ply: … and {} more warnings like these (header lines skipped)",
                        kLines - 10));

  std::string mtl = "newmtl a\n";
  for (int i = 0; i < kLines; ++i) mtl += "Kd spectral x.spd\n";
  const detail::ObjMaterials lib = detail::read_mtl(mtl, "m.mtl", ".");
  ASSERT_EQ(lib.warnings.size(), 11u);
  EXPECT_EQ(lib.warnings[10],
            fmt::format("m.mtl: … and {} more warnings like these (colours not RGB)", kLines - 10));

  test::TempDir dir;
  dir.write("m.mtl", "newmtl known\nKd 1 1 1\n");
  std::string obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
  for (int i = 0; i < 20000; ++i) obj += fmt::format("usemtl unknown{}\nf 1 2 3\n", i);
  const Mesh m = detail::read_obj(obj, "m.obj", dir.path());
  ASSERT_EQ(m.warnings.size(), 11u);
  EXPECT_EQ(m.warnings[10], "m.obj: … and 19990 more warnings like these (materials undefined)");
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(20));
}

// --quiet prints nothing but errors: not a flood of warnings either.
TEST(Warnings, QuietPrintsNone) {
  test::TempDir dir;
  std::string header = kPlyTriangle;
  for (int i = 0; i < 1000; ++i) header += "junk\n";
  const auto ply = dir.write("m.ply", header + kPlyBody);
  const auto out = (dir / "m.png").string();
  const test::CliResult loud =
      test::run_cli(fmt::format("render {} --width 8 --height 8 -o {}", ply.string(), out));
  EXPECT_EQ(loud.exit_code, 0) << loud.err;
  EXPECT_NE(loud.err.find("… and 990 more warnings like these"), std::string::npos) << loud.err;
  const test::CliResult quiet =
      test::run_cli(fmt::format("render {} --width 8 --height 8 -q -o {}", ply.string(), out));
  EXPECT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
}

const char* const kObjTriangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl b\nf 1 2 3\n";

// `mtllib a.mtl b.mtl` names two libraries; a single name with a space (as Blender writes it) is
// still one when a file has that name.
TEST(Obj, MtllibNamesSeveralLibraries) {
  test::TempDir dir;
  dir.write("a.mtl", "newmtl a\nKd 1 0 0\n");
  dir.write("b.mtl", "newmtl b\nKd 0 1 0\n");
  dir.write("my lib.mtl", "newmtl b\nKd 0 0 1\n");
  const Mesh two = detail::read_obj(std::string("mtllib a.mtl b.mtl\n") + kObjTriangle, "m.obj",
                                    dir.path());
  EXPECT_TRUE(two.warnings.empty()) << two.warnings[0];  // usemtl b is defined
  ASSERT_EQ(two.materials.size(), 2u);
  EXPECT_EQ(two.materials[0].kd, glm::vec3(1, 0, 0));
  EXPECT_EQ(two.materials[1].kd, glm::vec3(0, 1, 0));
  const Mesh spaced = detail::read_obj(std::string("mtllib my lib.mtl\n") + kObjTriangle,
                                       "m.obj", dir.path());
  EXPECT_TRUE(spaced.warnings.empty()) << spaced.warnings[0];
  ASSERT_EQ(spaced.materials.size(), 1u);
  EXPECT_EQ(spaced.materials[0].kd, glm::vec3(0, 0, 1));
}

// An MTL that starts with a UTF-8 byte-order mark is read, as an OBJ that does.
TEST(Obj, AnMtlWithAByteOrderMarkIsRead) {
  const detail::ObjMaterials lib = detail::read_mtl("\xEF\xBB\xBFnewmtl a\nKd 0.5 0.25 1\n",
                                                    "m.mtl", ".");
  ASSERT_EQ(lib.materials.size(), 1u);
  EXPECT_EQ(lib.materials[0].kd, glm::vec3(0.5f, 0.25f, 1.f));
}

// A library that is a directory, a device, a FIFO or a symlink loop is said to be what it is,
// not "missing"; the model renders with the default material.
TEST(Obj, AnUnreadableLibraryIsSaidForWhatItIs) {
  test::TempDir dir;
  std::filesystem::create_directory(dir / "folder.mtl");
  ASSERT_EQ(::mkfifo((dir / "fifo.mtl").c_str(), 0600), 0);
  std::filesystem::create_symlink(dir / "loop.mtl", dir / "loop.mtl");
  const std::pair<const char*, std::string> cases[] = {
      {"folder.mtl", "is a directory"},
      {"/dev/zero", "is not a regular file (a device, FIFO or socket)"},
      {"fifo.mtl", "is not a regular file (a device, FIFO or socket)"},
      {"loop.mtl", "cannot be read (Too many levels of symbolic links)"},
      {"gone.mtl", "is missing"}};
  for (const auto& [file, what] : cases) {
    const Mesh m = detail::read_obj(fmt::format("mtllib {}\n{}", file, kObjTriangle), "m.obj",
                                    dir.path());
    ASSERT_EQ(m.warnings.size(), 1u) << file;
    EXPECT_EQ(m.warnings[0], fmt::format("m.obj:1: its material library {} {}: the model renders "
                                         "with the default material",
                                         file, what));
  }
}

std::string obj_error(const std::string& text) {
  try {
    detail::read_obj(text, "m.obj", ".");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// A number beyond a float, or not a finite one, is refused with its line and its word; one too
// small for a float is 0, as a float holds it.
TEST(Obj, ANumberBeyondAFloatIsLocated) {
  EXPECT_EQ(obj_error("v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n"),
            "m.obj:2: v: '1e39' is beyond a float's range (±3.4e38)");
  EXPECT_EQ(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 nan\nf 1 2 3\n"),
            "m.obj:4: vt: 'nan' is not a finite number");
  EXPECT_EQ(obj_error("v 0 0 0\nv 1 0 0\nvn 0 -inf 0\nf 1 2 3\n"),
            "m.obj:3: vn: '-inf' is not a finite number");
  try {
    detail::read_mtl("newmtl a\nKd 1e39 0 0\n", "m.mtl", ".");
    ADD_FAILURE() << "Kd 1e39 read";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "m.mtl:2: Kd: '1e39' is beyond a float's range (±3.4e38)");
  }
  const Mesh tiny = detail::read_obj("v 1e-50 0 0\nv 1 0 0\nv 0 1 -1e-400\nf 1 2 3\n", "m.obj", ".");
  EXPECT_EQ(tiny.positions[0].x, 0.f);
  EXPECT_EQ(tiny.positions[2].z, 0.f);
}

// A concave face of more corners than ear clipping takes is fanned, with a warning (it was
// silent); a convex one of as many corners is no warning.
TEST(Mesh, ALargeConcaveFaceFannedIsAWarning) {
  test::TempDir dir;
  const auto star = [](int corners, bool concave) {
    std::string off = fmt::format("OFF\n{} 1 0\n", corners);
    for (int i = 0; i < corners; ++i) {
      const double a = 2 * M_PI * i / corners, r = concave && i % 2 ? 0.5 : 1.0;
      off += fmt::format("{} {} 0\n", r * std::cos(a), r * std::sin(a));
    }
    off += std::to_string(corners);
    for (int i = 0; i < corners; ++i) off += " " + std::to_string(i);
    return off + "\n";
  };
  const Mesh concave = load_mesh(dir.write("star.off", star(2000, true)));
  ASSERT_EQ(concave.warnings.size(), 1u);
  EXPECT_EQ(concave.warnings[0],
            (dir / "star.off").string() +
                ": 1 concave face of more than 1024 corners, cut as a fan from the first corner: "
                "it may cover more than the face");
  EXPECT_TRUE(load_mesh(dir.write("disc.off", star(2000, false))).warnings.empty());
  EXPECT_TRUE(load_mesh(dir.write("small.off", star(1000, true))).warnings.empty());  // clipped
}

// A colour beyond a float's range was accepted as a double and rendered infinite.
TEST(Input, AColourBeyondAFloatIsRefused) {
  EXPECT_EQ(test::parse_error("[[lights]]\ntype = \"point\"\nintensity = [1e39, 1, 1]\n"),
            "test.toml:3:13: lights[0].intensity must be at most 3.4e38 (a float's range)");
  EXPECT_EQ(test::parse_error("ambient = [1, 1e39, 1]\n"),
            "test.toml:1:11: ambient must be at most 3.4e38 (a float's range)");
  const test::CliResult r = test::run_cli("render --background 1e39,0,0 -o x.png");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err,
            "shadelab: error: --background: R, G and B are sRGB, each a number from 0 to 1, not "
            "'1e39,0,0' (see shadelab --help)\n");
}

// "--up=" gives the flag nothing, which CLI11 answered with the next argument ("-o").
TEST(Input, AFlagGivenAnEmptyValueIsRefusedByName) {
  const test::CliResult r = test::run_cli("render --up= -o x.png");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "shadelab: error: render: --up: an empty value (see shadelab --help)\n");
}

// A tetrahedron, framed as a model file is, at every power of ten from 10⁻²⁰ to 10³⁰: each core's
// image is the one at size 1 (to float rounding), or the size is refused naming the file —
// never NaN, never black.
TEST(Scale, EveryPowerOfTenIsACorrectImageOrALocatedRefusal) {
  test::TempDir dir;
  const auto model = [&](int exponent) {
    const double s = std::pow(10.0, exponent);
    return dir.write(fmt::format("t{}.obj", exponent),
                     fmt::format("v 0 0 0\nv {0:g} 0 0\nv 0 {0:g} 0\nv 0 0 {0:g}\n"
                                 "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
                                 s));
  };
  const auto render = [&](const std::filesystem::path& path, Core core, ShadingMode mode) {
    SceneFile scene = load_any_scene(path);
    scene.scene.image.width = scene.scene.image.height = 48;
    scene.render.shading = mode;
    frame_scene(scene.scene);
    const PreparedScene ps = prepare(scene);
    return render_frame(ps, FrameOptions().with_core(core)).image;
  };
  int refused = 0, rendered = 0;
  for (Core core : {Core::Raycast, Core::Scanline})
    for (ShadingMode mode : {ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong}) {
      const Image one = render(model(0), core, mode);
      for (int p = -20; p <= 30; p += (p < -6 || p >= 6) ? 1 : 3) {
        SCOPED_TRACE(fmt::format("10^{} {} {}", p, name_of(core), name_of(mode)));
        const auto path = model(p);
        try {
          const Image image = render(path, core, mode);
          double worst = 0;
          for (std::size_t i = 0; i < image.pixels.size(); ++i)
            for (int c = 0; c < 3; ++c) {
              ASSERT_TRUE(std::isfinite(image.pixels[i][c]));
              worst = std::max(worst, double(std::abs(image.pixels[i][c] - one.pixels[i][c])));
            }
          EXPECT_LE(worst, 1e-5);
          ++rendered;
        } catch (const InputError& e) {
          const std::string what = e.what();
          EXPECT_EQ(what.rfind(path.string() + ": the scene is ", 0), 0u) << what;
          EXPECT_NE(what.find("scale it"), std::string::npos) << what;
          // The tetrahedron is 1.7·10^p across, its fitted eye 3.4·10^p away: inside the
          // documented range for 10⁻⁸ to 10¹⁰, which render.
          EXPECT_TRUE(p < -8 || p > 10) << what;
          ++refused;
        }
      }
    }
  EXPECT_GT(rendered, 0);
  EXPECT_GT(refused, 0);
}

// A pixel that is not a number in either image is off, counted apart, and left out of the other
// figures (which stay numbers): compare never passes on one.
TEST(Compare, NonFinitePixelsAreOffAndCounted) {
  Image a(4, 1), b(4, 1);
  for (Image* im : {&a, &b})
    for (glm::vec3& p : im->pixels) p = glm::vec3(0.5f);
  a.pixels[1].y = std::numeric_limits<float>::quiet_NaN();
  b.pixels[2].z = std::numeric_limits<float>::infinity();
  b.pixels[3] = glm::vec3(0.75f);
  const Comparison c = compare_images(a, b, 0.5);  // 0.25 < 0.5: pixel 3 is not off
  EXPECT_EQ(c.non_finite, 2u);
  EXPECT_EQ(c.over_threshold, 2u);
  EXPECT_DOUBLE_EQ(c.over_fraction, 0.5);
  EXPECT_DOUBLE_EQ(c.max_error, 0.25);
  EXPECT_DOUBLE_EQ(c.rmse, std::sqrt(3 * 0.0625 / 6.0));  // pixels 0 and 3, 3 channels each
}

// "lights[8].shadows: at most 8 …": the colon the message lacked.
TEST(Input, TooManyShadowingLightsSaysWhichKey) {
  std::string toml;
  for (int i = 0; i < 9; ++i) toml += "[[lights]]\ntype = \"point\"\nshadows = true\n";
  const std::string e = test::parse_error(toml);
  EXPECT_NE(e.find("lights[8].shadows: at most 8 lights cast shadows"), std::string::npos) << e;
}

}  // namespace
}  // namespace shadelab
