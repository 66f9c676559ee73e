#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <iterator>
#include <limits>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <zlib.h>

#include "shadelab/compare.h"
#include "shadelab/error.h"
#include <fmt/format.h>

#include "image/image_codec.h"
#include "shadelab/image.h"
#include "tile/tiles.h"
#include "util.h"

namespace shadelab {
namespace {

TEST(Image, SrgbEncodingOfHalfIs188) {
  // 1.055 · 0.5^(1/2.4) − 0.055 = 0.7354 → 187.5 → 188.
  EXPECT_EQ(encode_srgb8(0.5f), 188);
  EXPECT_EQ(encode_srgb8(0.f), 0);
  EXPECT_EQ(encode_srgb8(1.f), 255);
  EXPECT_EQ(encode_srgb8(7.f), 255);  // clamped
  EXPECT_EQ(encode_srgb8(-1.f), 0);
  EXPECT_EQ(encode_srgb8(0.002f), 7);  // linear segment: 12.92 · 0.002 · 255 = 6.59
  for (int c = 0; c < 256; ++c) EXPECT_EQ(encode_srgb8(decode_srgb8(std::uint8_t(c))), c);
}

TEST(Image, PngIsSrgbTaggedEightBit) {
  test::TempDir dir;
  Image im(3, 2, glm::vec3(0.5f));
  const std::string path = (dir / "half.png").string();
  write_image(im, path);
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
  EXPECT_EQ(in->spec().get_string_attribute("oiio:ColorSpace"), "sRGB");
  std::vector<std::uint8_t> px(3 * 2 * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
  for (std::uint8_t v : px) EXPECT_EQ(v, 188);
}

TEST(Image, ExrRoundTripsLinearFloats) {
  test::TempDir dir;
  Image im(4, 3);
  for (std::size_t i = 0; i < im.pixels.size(); ++i)
    im.pixels[i] = glm::vec3(0.1f * i, 3.75f + i, -0.015625f * i);  // beyond [0, 1] both ways
  const std::string path = (dir / "float.exr").string();
  write_image(im, path);
  const Image back = read_image(path);
  ASSERT_EQ(back.width, 4);
  ASSERT_EQ(back.height, 3);
  for (std::size_t i = 0; i < im.pixels.size(); ++i) EXPECT_EQ(back.pixels[i], im.pixels[i]) << i;
}

// An EXR written by another program: half floats with a data window off the origin are read by
// the EXR module as the window's floats; one with no R, G, B or Y channel (here only Z), which
// the EXR module does not read, by the image module, as grey.
TEST(Image, ExrsOfOtherWritersAreRead) {
  test::TempDir dir;
  const auto write = [&](const std::string& name, const std::vector<std::string>& channels,
                         OIIO::TypeDesc type, int x, int y) {
    const std::string path = (dir / name).string();
    OIIO::ImageSpec spec(3, 2, int(channels.size()), type);
    spec.x = x, spec.y = y;
    spec.channelnames = channels;
    std::vector<float> v(std::size_t(3 * 2) * channels.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = 0.25f * float(i);  // exact in half
    auto out = OIIO::ImageOutput::create(path);
    EXPECT_TRUE(out && out->open(path, spec) && out->write_image(OIIO::TypeDesc::FLOAT, v.data()) &&
                out->close());
    return path;
  };
  const std::string half = write("half.exr", {"R", "G", "B"}, OIIO::TypeDesc::HALF, 5, 7);
  const std::string depth = write("depth.exr", {"Z"}, OIIO::TypeDesc::FLOAT, 0, 0);
  ImageCodec::Decoded d;
  const auto any = [](int, int, int, int) { return true; };
  EXPECT_EQ(exr_codec().read(half, d, any), "");  // the EXR module reads it itself
  EXPECT_EQ(exr_codec().read(depth, d, any), "no R, G, B or Y channel");
  const Image rgb = read_image(half);
  ASSERT_EQ(rgb.width, 3);
  ASSERT_EQ(rgb.height, 2);
  for (std::size_t i = 0; i < rgb.pixels.size(); ++i)
    EXPECT_EQ(rgb.pixels[i], glm::vec3(0.75f * i, 0.75f * i + 0.25f, 0.75f * i + 0.5f)) << i;
  const Image z = read_image(depth);
  ASSERT_EQ(z.width, 3);
  for (std::size_t i = 0; i < z.pixels.size(); ++i)
    EXPECT_EQ(z.pixels[i], glm::vec3(0.25f * i)) << i;
}

TEST(Image, WriteLeavesNoTemporaryFileAndReplacesAtomically) {
  test::TempDir dir;
  const std::string path = (dir / "a.tif").string();
  write_image(Image(5, 5, glm::vec3(0.25f)), path);
  write_image(Image(5, 5, glm::vec3(0.75f)), path);
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir.path())) ++files, (void)e;
  EXPECT_EQ(files, 1);
  EXPECT_NEAR(read_image(path).at(2, 2).x, 0.75f, 0.01f);
}

TEST(Image, UnwritableOutputsAreRefusedBeforeRendering) {
  test::TempDir dir;
  EXPECT_THROW(check_output_path((dir / "x.nosuchformat").string()), InputError);
  EXPECT_THROW(check_output_path((dir / "missing/x.png").string()), InputError);
  EXPECT_THROW(check_output_path((dir / "noextension").string()), InputError);
  EXPECT_NO_THROW(check_output_path((dir / "ok.exr").string()));
}

TEST(Image, FailedWriteLeavesExistingFileUntouched) {
  test::TempDir dir;
  const auto path = dir.write("keep.png", "precious bytes");
  // An image no encoder takes (no pixels): the write fails after opening its file, in
  // shadelab's own PNG writer and in OpenImageIO's.
  EXPECT_THROW(write_image(Image(0, 0), path.string()), RunError);
  EXPECT_THROW(write_image(Image(0, 0), (dir / "keep.tif").string()), RunError);
  EXPECT_EQ(test::read_bytes(path), "precious bytes");
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir.path())) ++files, (void)e;
  EXPECT_EQ(files, 1) << "the temporary file must be removed";
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The extensions check_output_path() takes without loading the image module are ones the module
// writes: each gives a whole file that OpenImageIO reads back at the right size.
TEST(Image, EveryExtensionTakenWithoutLoadingTheModuleIsWritten) {
  test::TempDir dir;
  const Image image(5, 3, glm::vec3(0.25f, 0.5f, 0.75f));
  for (const std::string& ext : writable_without_loading()) {
    const std::string path = (dir / ("x" + ext)).string();
    ASSERT_NO_THROW(write_image(image, path)) << ext;
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in) << ext << ": " << OIIO::geterror();
    EXPECT_EQ(in->spec().width, 5) << ext;
    EXPECT_EQ(in->spec().height, 3) << ext;
  }
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The table encoder gives the formula's code on every float from 2⁻¹³ to 1 (109 million of
// them) and on the values around them: below 2⁻¹³, 0 and −0, negatives, above 1, infinities,
// NaN of either sign.
TEST(Image, TableSrgbEncodingEqualsTheFormulaOnEveryFloat) {
  constexpr std::size_t kChunk = 1 << 20;
  std::vector<float> values(kChunk);
  std::vector<std::uint8_t> codes(kChunk);
  const std::uint32_t first = __builtin_bit_cast(std::uint32_t, std::ldexp(1.f, -13));
  const std::uint32_t last = __builtin_bit_cast(std::uint32_t, 1.f);
  std::size_t mismatches = 0;
  for (std::uint32_t b = first; b <= last; b += kChunk) {
    const std::size_t n = std::min<std::size_t>(kChunk, std::size_t(last - b) + 1);
    for (std::size_t i = 0; i < n; ++i) values[i] = __builtin_bit_cast(float, b + std::uint32_t(i));
    encode_srgb8(values.data(), codes.data(), n);
    for (std::size_t i = 0; i < n; ++i)
      if (codes[i] != encode_srgb8(values[i]) && mismatches++ < 5)
        ADD_FAILURE() << values[i] << ": " << int(codes[i]) << " vs " << int(encode_srgb8(values[i]));
  }
  EXPECT_EQ(mismatches, 0u);
  const float edge[] = {0.f, -0.f, -1.f, 1e-30f, std::ldexp(1.f, -13) * 0.999f, 1.5e-4f, 1.f,
                        1.0001f, 7.f, std::numeric_limits<float>::infinity(),
                        -std::numeric_limits<float>::infinity(),
                        std::numeric_limits<float>::denorm_min(),
                        std::numeric_limits<float>::quiet_NaN(),
                        -std::numeric_limits<float>::quiet_NaN()};
  std::uint8_t out[std::size(edge)];
  encode_srgb8(edge, out, std::size(edge));
  for (std::size_t i = 0; i < std::size(edge); ++i)
    EXPECT_EQ(int(out[i]), int(encode_srgb8(edge[i]))) << edge[i];
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// shadelab's own PNG writer (png.h), read back by OpenImageIO's (libpng's) decoder: every level
// gives the pixels' sRGB codes, on an image of several 32-row strips (the last one short) whose
// rows make every filter worth choosing; and the bytes do not depend on the thread count.
TEST(Image, BuiltInPngDecodesToTheSrgbCodesAtEveryLevelAndThreadCount) {
  test::TempDir dir;
  const int w = 67, h = 101;  // 3 full strips and a short one; an odd row length
  Image im(w, h);
  std::uint64_t state = 12345;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      const float noise = float(state >> 40) / float(1u << 24);
      // Flat bands, ramps across and down, and noise: None, Sub, Up, Average and Paeth rows.
      const float v = y < 20 ? 0.25f : y < 50 ? float(x) / w : y < 80 ? float(y) / h : noise;
      im.pixels[std::size_t(y) * w + x] = glm::vec3(v, 1.f - v, 0.5f * v);
    }
  std::vector<std::uint8_t> codes(im.pixels.size() * 3);
  encode_srgb8(&im.pixels[0].x, codes.data(), codes.size());
  for (const int level : {0, 1, 2, 6, 9}) {
    std::string bytes[2];
    for (const int threads : {1, 2}) {
      const ScopedThreads scoped(threads);
      const std::string path = (dir / fmt::format("l{}t{}.png", level, threads)).string();
      write_image(im, path, WriteOptions{level});
      bytes[threads - 1] = test::read_bytes(path);
      auto in = OIIO::ImageInput::open(path);
      ASSERT_TRUE(in) << OIIO::geterror();
      ASSERT_EQ(in->spec().width, w);
      ASSERT_EQ(in->spec().height, h);
      EXPECT_EQ(in->spec().get_string_attribute("Software"), "shadelab");
      std::vector<std::uint8_t> read(codes.size());
      ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, read.data())) << level;
      EXPECT_EQ(read, codes) << "level " << level << ", " << threads << " threads";
    }
    EXPECT_EQ(bytes[0], bytes[1]) << "level " << level;
  }
}

// The filter bytes of a PNG's rows, from its IDAT chunks inflated (no decoder of the writer's).
std::vector<int> png_row_filters(const std::string& file, std::size_t row_bytes, int rows) {
  std::string idat;
  for (std::size_t at = 8; at + 12 <= file.size();) {
    const auto byte = [&](std::size_t i) { return std::uint32_t(std::uint8_t(file[i])); };
    const std::uint32_t n = byte(at) << 24 | byte(at + 1) << 16 | byte(at + 2) << 8 | byte(at + 3);
    if (file.compare(at + 4, 4, "IDAT") == 0) idat += file.substr(at + 8, n);
    at += 12 + n;
  }
  std::vector<std::uint8_t> raw((row_bytes + 1) * std::size_t(rows));
  uLongf size = uLongf(raw.size());
  EXPECT_EQ(uncompress(raw.data(), &size, reinterpret_cast<const Bytef*>(idat.data()),
                       uLong(idat.size())),
            Z_OK);
  std::vector<int> filters;
  for (int y = 0; y < rows; ++y) filters.push_back(raw[std::size_t(y) * (row_bytes + 1)]);
  return filters;
}

// A row the writer filters with Paeth, where the predictor ties: at pixels where |a − c| =
// |a + b − 2c| < |b − c| (a left, b above, c above-left) the specification takes b, not c. The
// grey rows were found by search so that Paeth has the least sum even with the other tie-break,
// and the file is read back by libpng.
TEST(Image, PaethRowsWhoseTiesGoToTheByteAbove) {
  const std::uint8_t above[] = {40, 44, 52, 40, 52, 44, 52, 52, 52, 40};
  const std::uint8_t row[] = {40, 40, 52, 44, 44, 40, 40, 44, 44, 40};
  const int w = int(std::size(row));
  int ties = 0;
  for (int i = 1; i < w; ++i) {
    const int a = row[i - 1], b = above[i], c = above[i - 1];
    ties += std::abs(a - c) == std::abs(a + b - 2 * c) && std::abs(a - c) < std::abs(b - c);
  }
  ASSERT_GT(ties, 0);  // the case this test is for
  Image im(w, 2);
  for (int x = 0; x < w; ++x) {
    im.pixels[std::size_t(x)] = glm::vec3(decode_srgb8(above[x]));
    im.pixels[std::size_t(w + x)] = glm::vec3(decode_srgb8(row[x]));
    ASSERT_EQ(encode_srgb8(decode_srgb8(row[x])), row[x]);
  }
  test::TempDir dir;
  const std::string path = (dir / "paeth.png").string();
  write_image(im, path, WriteOptions{6});
  EXPECT_EQ(png_row_filters(test::read_bytes(path), std::size_t(w) * 3, 2)[1], 4);  // Paeth
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in) << OIIO::geterror();
  std::vector<std::uint8_t> read(std::size_t(w) * 2 * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, read.data()));
  for (int x = 0; x < w; ++x) {
    EXPECT_EQ(int(read[std::size_t(x) * 3]), above[x]) << "above, x = " << x;
    EXPECT_EQ(int(read[std::size_t(w + x) * 3]), row[x]) << "row, x = " << x;
  }
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// compare_images with a mask counts only the flagged pixels: a difference outside the mask is
// no error, the same difference inside it is.
TEST(Compare, AMaskKeepsOutThePixelsItDoesNotFlag) {
  Image a(4, 2, glm::vec3(0.5f)), b = a;
  b.pixels[1] = glm::vec3(0.9f, 0.5f, 0.5f);  // one pixel off by 0.4
  std::vector<std::uint8_t> mask(8, 1);
  mask[1] = 0;
  const Comparison masked = compare_images(a, b, 0.01, {}, {}, &mask);
  EXPECT_EQ(masked.max_error, 0.0);
  EXPECT_EQ(masked.over_threshold, 0u);
  EXPECT_EQ(masked.rmse, 0.0);
  mask[1] = 1, mask[0] = 0;
  const Comparison counted = compare_images(a, b, 0.01, {}, {}, &mask);
  EXPECT_NEAR(counted.max_error, 0.4, 1e-6);
  EXPECT_EQ(counted.over_threshold, 1u);
  EXPECT_NEAR(counted.over_fraction, 1.0 / 7.0, 1e-12);  // of the 7 flagged pixels
}

}  // namespace
}  // namespace shadelab
