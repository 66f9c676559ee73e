#include <gtest/gtest.h>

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
