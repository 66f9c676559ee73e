#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <limits>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "shadelab/error.h"
#include "shadelab/image.h"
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
  // An image OpenImageIO cannot encode (no pixels): the write fails after opening its file.
  EXPECT_THROW(write_image(Image(0, 0), path.string()), RunError);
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
// them) and on the values around them: below 2⁻¹³, 0 and −0, negatives, above 1, infinities.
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
                        std::numeric_limits<float>::denorm_min()};
  std::uint8_t out[std::size(edge)];
  encode_srgb8(edge, out, std::size(edge));
  for (std::size_t i = 0; i < std::size(edge); ++i)
    EXPECT_EQ(int(out[i]), int(encode_srgb8(edge[i]))) << edge[i];
}

}  // namespace
}  // namespace shadelab
