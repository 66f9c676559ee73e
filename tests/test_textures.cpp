// Texture files as their formats mean them: channels (grey, grey + alpha, RGB, RGBA, palette),
// depths (1 to 16 bits), the colour space the file states, and sizes refused from the header
// before a texel is allocated. The PNGs are written here byte by byte (zlib alone), so that the
// decoder is held against the format, not against another decoder.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <zlib.h>

#include "shadelab/error.h"
#include "shadelab/mesh.h"
#include "shadelab/scene.h"
#include "shadelab/texture.h"
#include "tile/tiles.h"
#include "util.h"

namespace shadelab {
namespace {

// sRGB's decode in double, from its definition.
double srgb_to_linear(double s) {
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

void put32(std::string& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out += char(v >> s & 0xff);
}

void chunk(std::string& png, const char* type, const std::string& data) {
  put32(png, std::uint32_t(data.size()));
  std::string body = std::string(type, 4) + data;
  png += body;
  put32(png, std::uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
}

struct PngSpec {
  std::uint32_t width = 1, height = 1;
  int depth = 8, colour = 2;  // PNG's colour types: 0 grey, 2 RGB, 3 palette, 4 grey+alpha, 6 RGBA
  std::string palette;        // PLTE's bytes
  std::string extra;          // chunks before IDAT (gAMA, sRGB), whole
  bool truncate = false;      // IDAT holds the first row only, and no IEND follows
};

// A PNG of `rows` (each row's bytes as the format packs them, without the filter byte).
std::string make_png(const PngSpec& p, const std::vector<std::string>& rows) {
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  put32(ihdr, p.width);
  put32(ihdr, p.height);
  ihdr += char(p.depth), ihdr += char(p.colour), ihdr += '\0', ihdr += '\0', ihdr += '\0';
  chunk(png, "IHDR", ihdr);
  if (!p.palette.empty()) chunk(png, "PLTE", p.palette);
  png += p.extra;
  std::string raw;
  for (const std::string& r : rows) raw += '\0' + r;
  uLongf n = compressBound(uLong(raw.size()));
  std::string z(n, '\0');
  compress2(reinterpret_cast<Bytef*>(z.data()), &n, reinterpret_cast<const Bytef*>(raw.data()),
            uLong(raw.size()), 9);
  z.resize(n);
  chunk(png, "IDAT", z);
  if (!p.truncate) chunk(png, "IEND", "");
  return png;
}

PngSpec png_spec(int colour, int depth = 8) {
  PngSpec p;
  p.colour = colour, p.depth = depth;
  return p;
}

std::string gama(std::uint32_t gamma_times_100000) {
  std::string data, out;
  put32(data, gamma_times_100000);
  chunk(out, "gAMA", data);
  return out;
}

// A quad textured by `image` (its bytes, written as `name`), loaded as load_mesh loads it.
Mesh textured_quad_mesh(const test::TempDir& dir, const std::string& name,
                        const std::string& image) {
  dir.write(name, image);
  dir.write("quad.mtl", "newmtl tex\nKd 1 1 1\nmap_Kd " + name + "\n");
  dir.write("quad.obj",
            "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
            "vt 0 1\nusemtl tex\nf 1/1 2/2 3/3 4/4\n");
  return load_mesh(dir.path() / "quad.obj");
}

glm::vec3 first_texel(const test::TempDir& dir, const PngSpec& spec,
                      const std::vector<std::string>& rows) {
  const Mesh m = textured_quad_mesh(dir, "t.png", make_png(spec, rows));
  EXPECT_EQ(m.textures.size(), 1u);
  if (m.textures.empty() || !m.textures[0]) return glm::vec3(-1.f);
  return m.textures[0]->texel(0, 0);
}

void expect_grey(const glm::vec3& c, double linear) {
  EXPECT_NEAR(c.x, linear, 1e-6);
  EXPECT_NEAR(c.y, linear, 1e-6);
  EXPECT_NEAR(c.z, linear, 1e-6);
}

TEST(TextureFile, GreyAndGreyWithAlphaReadAsGrey) {
  test::TempDir dir;
  const double want = srgb_to_linear(172 / 255.0);
  expect_grey(first_texel(dir, png_spec(0), {"\xac"}), want);
  expect_grey(first_texel(dir, png_spec(4), {std::string("\xac\x32")}), want);  // alpha 50
}

TEST(TextureFile, AlphaIsNotMultipliedIntoTheColour) {
  test::TempDir dir;
  expect_grey(first_texel(dir, png_spec(6), {std::string("\xac\xac\xac\x32")}),
              srgb_to_linear(172 / 255.0));
}

TEST(TextureFile, SixteenBitSamplesAreDecodedFromSrgbLikeEightBitOnes) {
  test::TempDir dir;
  // 172 · 257 = 44204: the 16-bit code of the same fraction as 8-bit 172.
  expect_grey(first_texel(dir, png_spec(2, 16), {std::string("\xac\xac\xac\xac\xac\xac")}),
              srgb_to_linear(172 / 255.0));
  expect_grey(first_texel(dir, png_spec(0, 16), {std::string("\x80\x00", 2)}),
              srgb_to_linear(32768 / 65535.0));
}

TEST(TextureFile, AFileThatSaysLinearIsNotDecoded) {
  test::TempDir dir;
  PngSpec linear;
  linear.extra = gama(100000);  // gamma 1.0
  expect_grey(first_texel(dir, linear, {"\xac\xac\xac"}), 172 / 255.0);
  linear.depth = 16;
  expect_grey(first_texel(dir, linear, {std::string("\xac\xac\xac\xac\xac\xac")}), 172 / 255.0);
  PngSpec gamma22;  // 1/2.2: an sRGB-like curve, decoded as sRGB
  gamma22.extra = gama(45455);
  expect_grey(first_texel(dir, gamma22, {"\xac\xac\xac"}), srgb_to_linear(172 / 255.0));
}

TEST(TextureFile, PaletteAndLowDepthGreyExpandToTheirColours) {
  test::TempDir dir;
  PngSpec pal;
  pal.colour = 3, pal.depth = 4, pal.width = 2;
  pal.palette = std::string("\x00\x00\x00\xac\x20\x60", 6);  // entries 0 and 1
  const Mesh m = textured_quad_mesh(dir, "p.png", make_png(pal, {std::string("\x01", 1)}));
  ASSERT_TRUE(m.textures.at(0));
  const glm::vec3 a = m.textures[0]->texel(0, 0), b = m.textures[0]->texel(1, 0);
  EXPECT_EQ(a, glm::vec3(0.f));
  EXPECT_NEAR(b.x, srgb_to_linear(0xac / 255.0), 1e-6);
  EXPECT_NEAR(b.y, srgb_to_linear(0x20 / 255.0), 1e-6);
  EXPECT_NEAR(b.z, srgb_to_linear(0x60 / 255.0), 1e-6);
  PngSpec bits;
  bits.colour = 0, bits.depth = 1, bits.width = 8;
  const Mesh g = textured_quad_mesh(dir, "g.png", make_png(bits, {std::string("\x80", 1)}));
  ASSERT_TRUE(g.textures.at(0));
  EXPECT_EQ(g.textures[0]->texel(0, 0), glm::vec3(1.f));
  EXPECT_EQ(g.textures[0]->texel(1, 0), glm::vec3(0.f));
}

long peak_rss_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// A 74-byte file that claims 25000² (or 60000²) is refused from its header: located, at once,
// and without the gigabytes it claims.
TEST(TextureFile, AHeaderOverTheLimitIsRefusedBeforeAnythingIsAllocated) {
  for (std::uint32_t side : {25000u, 60000u}) {
    test::TempDir dir;
    PngSpec bomb;
    bomb.width = bomb.height = side;
    bomb.truncate = true;
    const std::string png = make_png(bomb, {std::string(3, '\0')});
    const long before = peak_rss_kib();
    const std::string error = [&] {
      try {
        textured_quad_mesh(dir, "bomb.png", png);
      } catch (const InputError& e) {
        return std::string(e.what());
      }
      return std::string("(no error)");
    }();
    EXPECT_EQ(error, fmt::format("{}: the texture of material 'tex': {}: is {}×{} with 3 "
                                 "channels: {:.3g} samples, more than the {:.3g} a texture may "
                                 "have",
                                 (dir / "quad.obj").string(), (dir / "bomb.png").string(), side,
                                 side, 3.0 * side * side, double(kMaxTextureSamples)));
    EXPECT_LT(peak_rss_kib() - before, 64 * 1024);
  }
}

// Within the limit, a file that claims 16000² but holds one row costs one row, not 768 MB.
TEST(TextureFile, AFileThatEndsEarlyCostsOnlyTheRowsItHas) {
  test::TempDir dir;
  PngSpec liar;
  liar.width = liar.height = 16000;
  liar.truncate = true;
  const std::string png = make_png(liar, {std::string(3 * 16000, '\x40')});
  const long before = peak_rss_kib();
  dir.write("liar.png", png);
  dir.write("quad.mtl", "newmtl tex\nKd 1 1 1\nmap_Kd liar.png\n");
  dir.write("quad.obj", "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                        "usemtl tex\nf 1/1 2/2 3/3\n");
  // A file that cannot be decoded is a warning, and the material untextured.
  const Mesh m = load_mesh(dir / "quad.obj");
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("liar.png: cannot be decoded (PNG): corrupt data: "),
            std::string::npos)
      << m.warnings[0];
  EXPECT_FALSE(m.textures[0]);
#if !defined(__SANITIZE_ADDRESS__)  // AddressSanitizer writes the shadow of what is allocated
  EXPECT_LT(peak_rss_kib() - before, 128 * 1024);
#endif
  (void)before;
}

// One line: the decoder's reason folded into shadelab's message, nothing printed by libpng.
TEST(TextureFile, ACorruptFileIsOneLineWithTheDecodersReason) {
  test::TempDir dir;
  std::string png = make_png(PngSpec{}, {"\x10\x20\x30"});
  png[png.find("IDAT") + 6] ^= 0x5a;  // the zlib stream's first bytes
  testing::internal::CaptureStderr();
  const Mesh m = textured_quad_mesh(dir, "bad.png", png);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  ASSERT_EQ(m.warnings.size(), 1u);
  const std::string message = m.warnings[0];
  EXPECT_NE(message.find("bad.png: cannot be decoded (PNG): "), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
  EXPECT_EQ(message.find("\\n"), std::string::npos);
  EXPECT_GT(message.size(), message.find("(PNG): ") + 8);  // a reason follows
}

// All of a scene's textures share one budget, checked from each header.
TEST(TextureFile, TheScenesTexturesShareABudget) {
  test::TempDir dir;
  PngSpec big;
  big.width = big.height = 1;
  dir.write("a.png", make_png(big, {"\x10\x20\x30"}));
  TextureBudget budget;
  budget.limit = 5;  // bytes: one 1×1 RGB texture (3) fits, a second does not
  dir.write("quad.mtl", "newmtl tex\nKd 1 1 1\nmap_Kd a.png\n");
  dir.write("quad.obj", "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                        "usemtl tex\nf 1/1 2/2 3/3\n");
  EXPECT_NO_THROW(load_mesh(dir / "quad.obj", &budget));
  EXPECT_EQ(budget.used, 3u);
  try {
    load_mesh(dir / "quad.obj", &budget);
    ADD_FAILURE() << "the second texture fit";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("brings the scene's textures to"), std::string::npos)
        << e.what();
  }
  // A morph target's textures are never shown, and never decoded.
  std::remove((dir / "a.png").string().c_str());
  EXPECT_NO_THROW(load_mesh(dir / "quad.obj", nullptr));
}

// A model's textures are decoded on several threads at once, and what the materials get is what
// decoding them one after another gives: each its own file's texels (a file shared by two
// materials decoded once), a missing file's warning in its material's turn, the bytes charged,
// and — when the textures together are over the budget — the refusal of the texture that
// brings them over in material order, not of whichever thread got there last.
TEST(TextureFile, TexturesDecodedTogetherAreTheTexturesDecodedInTurn) {
  test::TempDir dir;
  // The last material's texture is the first file by name: textures decoded in the files'
  // order and admitted as they come would refuse another.
  for (std::uint32_t w : {1u, 2u, 3u, 4u}) {
    PngSpec spec;
    spec.width = w;
    dir.write(fmt::format("{}{}.png", w == 4 ? "a" : "t", w),
              make_png(spec, {std::string(3 * w, char(40 * w))}));
  }
  dir.write("m.mtl",
            "newmtl a\nmap_Kd t1.png\nnewmtl b\nmap_Kd t2.png\nnewmtl gone\nmap_Kd missing.png\n"
            "newmtl c\nmap_Kd t3.png\nnewmtl a_again\nmap_Kd t1.png\nnewmtl d\nmap_Kd a4.png\n");
  std::string obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";
  for (const char* m : {"a", "b", "gone", "c", "a_again", "d"})
    obj += fmt::format("usemtl {}\nf 1/1 2/2 3/3\n", m);
  dir.write("m.obj", obj);
  for (int threads : {1, 2, 3}) {
    const ScopedThreads scope(threads);
    TextureBudget budget;
    const Mesh mesh = load_mesh(dir / "m.obj", &budget);
    ASSERT_EQ(mesh.textures.size(), 6u);
    const int widths[] = {1, 2, 0, 3, 1, 4};
    for (std::size_t i = 0; i < 6; ++i) {
      if (widths[i] == 0) {
        EXPECT_EQ(mesh.textures[i], nullptr);
        continue;
      }
      ASSERT_NE(mesh.textures[i], nullptr) << i;
      EXPECT_EQ(mesh.textures[i]->width, widths[i]) << i;
      EXPECT_EQ(mesh.textures[i]->codes8[0], std::uint8_t(40 * widths[i])) << i;
    }
    EXPECT_EQ(mesh.textures[0], mesh.textures[4]);  // one file, decoded once
    EXPECT_EQ(budget.used, 3u * (1 + 2 + 3 + 4));
    ASSERT_EQ(mesh.warnings.size(), 1u);
    EXPECT_NE(mesh.warnings[0].find("material 'gone': " + (dir / "missing.png").string() +
                                    ": no such file"),
              std::string::npos)
        << mesh.warnings[0];
    // 3 + 6 + 9 bytes fit in 20; a4's 12 more do not, whichever thread decoded what first.
    for (int run = 0; run < 10; ++run) {
      TextureBudget tight;
      tight.limit = 20;
      try {
        load_mesh(dir / "m.obj", &tight);
        ADD_FAILURE() << "the textures fit";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("the texture of material 'd': " +
                                             (dir / "a4.png").string() + ": 4×1, brings the "
                                             "scene's textures to"),
                  std::string::npos)
            << e.what();
      }
    }
  }
}

// A JPEG decodes to what OpenImageIO reads from it (8-bit codes, sRGB-decoded), colour and grey.
TEST(TextureFile, JpegDecodesAsOpenImageIoReadsIt) {
  test::TempDir dir;
  for (int channels : {3, 1}) {
    const std::string path = (dir / fmt::format("t{}.jpg", channels)).string();
    const int w = 37, h = 21;
    std::vector<std::uint8_t> px(std::size_t(w) * h * channels);
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = std::uint8_t((i * 7919) % 251);
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(path, OIIO::ImageSpec(w, h, channels, OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in);
    std::vector<std::uint8_t> back(px.size());
    ASSERT_TRUE(in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, back.data()));
    const Mesh m = textured_quad_mesh(dir, fmt::format("t{}.jpg", channels), test::read_bytes(path));
    ASSERT_TRUE(m.textures.at(0));
    const Texture& t = *m.textures[0];
    ASSERT_EQ(t.width, w);
    ASSERT_EQ(t.height, h);
    EXPECT_EQ(t.channels, channels);
    int off = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c) {
          const std::uint8_t code = back[(std::size_t(y) * w + x) * channels + (channels == 1 ? 0 : c)];
          off += std::abs(t.texel(x, y)[c] - float(srgb_to_linear(code / 255.0))) > 1e-6f;
        }
    EXPECT_EQ(off, 0) << channels << " channels";
  }
}

// A GLB's embedded image is decoded from memory: nothing is written to the temporary
// directory, so a symlink planted there (under the name shadelab once used) is never followed.
TEST(TextureFile, EmbeddedImagesNeverTouchTheTemporaryDirectory) {
  test::TempDir dir, tmp;
  const std::string png = make_png(PngSpec{}, {"\x10\x20\x30"});
  const nlohmann::json white = {{"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 0.0}};
  dir.write("quad.glb", test::gltf_quad(white, png, true));
  dir.write("victim", "precious");
  for (int n = 0; n < 4; ++n)
    std::filesystem::create_symlink(dir / "victim",
                                    tmp / fmt::format("shadelab-texture-{}-{}.png", ::getpid(), n));
  const char* old = std::getenv("TMPDIR");
  const std::string saved = old ? old : "";
  ::setenv("TMPDIR", tmp.path().c_str(), 1);
  const Mesh m = load_mesh(dir / "quad.glb");
  if (old) ::setenv("TMPDIR", saved.c_str(), 1); else ::unsetenv("TMPDIR");
  ASSERT_TRUE(m.textures.at(0));
  EXPECT_NEAR(m.textures[0]->texel(0, 0).x, srgb_to_linear(0x10 / 255.0), 1e-6);
  EXPECT_EQ(test::read_bytes(dir / "victim"), "precious");
  EXPECT_EQ(test::directory_listing(tmp.path()).size(), 4u);
  // A temporary directory that cannot be written (missing, full) is none of a GLB's business:
  // its image was reported as bad input (exit 2) when the temporary's write failed.
  const test::CliResult r = test::run_cli(
      fmt::format("render {} --width 16 --height 16 -q -o {}", (dir / "quad.glb").string(),
                  (dir / "q.png").string()),
      "export TMPDIR=/nonexistent/shadelab;");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

// An embedded image of no bytes: the material renders untextured, with a warning naming it.
TEST(TextureFile, AnEmptyEmbeddedImageIsAWarning) {
  test::TempDir dir;
  const nlohmann::json white = {{"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 0.0}};
  // An image of one byte in the binary chunk, its bufferView then cut to none.
  std::string glb = test::gltf_quad(white, "x", true);
  const std::string view = "\"byteLength\":1,\"byteOffset\":140";
  const std::size_t at = glb.find(view);
  ASSERT_NE(at, std::string::npos) << glb.substr(20, 800);
  glb.replace(at, view.size(), "\"byteLength\":0,\"byteOffset\":140");
  dir.write("empty.glb", glb);
  const test::CliResult r = test::run_cli("info " + (dir / "empty.glb").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("the texture of material 0 is an embedded image of no bytes: the material is "
                       "untextured"),
            std::string::npos)
      << r.out;
  const test::CliResult render = test::run_cli(fmt::format(
      "render {} --width 16 --height 16 -o {}", (dir / "empty.glb").string(),
      (dir / "e.png").string()));
  EXPECT_EQ(render.exit_code, 0) << render.err;
  EXPECT_NE(render.err.find("shadelab: warning: "), std::string::npos) << render.err;
  // --quiet prints nothing but errors (docs/cli.md): not the warning either.
  const test::CliResult quiet = test::run_cli(fmt::format(
      "render {} --width 16 --height 16 -q -o {}", (dir / "empty.glb").string(),
      (dir / "e.png").string()));
  EXPECT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
}

// One file reached through a symlink and by its own name is decoded once: both materials hold
// the same texture (an 18000² PNG reached both ways took 1.9 GB), charged once.
TEST(TextureFile, OneFileByTwoNamesIsDecodedOnce) {
  test::TempDir dir;
  PngSpec spec = png_spec(2);
  spec.width = spec.height = 2;
  dir.write("wood.png", make_png(spec, {std::string(6, '\x80'), std::string(6, '\x40')}));
  std::filesystem::create_symlink(dir / "wood.png", dir / "alias.png");
  dir.write("two.mtl", "newmtl a\nKd 1 1 1\nmap_Kd wood.png\nnewmtl b\nKd 1 1 1\nmap_Kd alias.png\n");
  dir.write("two.obj", "mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\n"
                       "vt 0 1\nusemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 2/2 4/1 3/3\n");
  TextureBudget budget;
  const Mesh m = load_mesh(dir / "two.obj", &budget);
  ASSERT_EQ(m.textures.size(), 2u);
  ASSERT_TRUE(m.textures[0]);
  EXPECT_EQ(m.textures[0], m.textures[1]);
  EXPECT_EQ(budget.used, 2u * 2u * 3u);  // one 2×2 RGB texture's samples
}

// A scene that gives an object its own material never shows the file's textures: they are not
// read, so a missing or broken one is no error.
TEST(TextureFile, ASceneMaterialLeavesTheFilesTexturesUnread) {
  test::TempDir dir;
  textured_quad_mesh(dir, "t.png", make_png(PngSpec{}, {"\x10\x20\x30"}));
  std::remove((dir / "t.png").string().c_str());
  EXPECT_EQ(load_mesh(dir / "quad.obj").warnings.size(), 1u);  // read alone: a missing file
  const SceneFile s = test::scene_from_toml(
      "[materials.red]\nkd = [1, 0, 0]\n[[objects]]\nmesh = \"quad.obj\"\nmaterial = \"red\"\n",
      dir.path());
  ASSERT_EQ(s.scene.objects.size(), 1u);
  EXPECT_TRUE(s.scene.objects[0].mesh.textures.empty());
  EXPECT_TRUE(s.scene.warnings.empty());
}

}  // namespace
}  // namespace shadelab
