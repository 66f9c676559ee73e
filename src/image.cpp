#include "shadelab/image.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include "shadelab/error.h"

namespace shadelab {

namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool is_float_format(const std::string& ext) {
  return ext == ".exr" || ext == ".hdr";
}

// A name in the same directory (so the rename is atomic) that keeps the extension (so
// OpenImageIO picks the same format): dir/.name.tmp.PID.ext
std::string temporary_beside(const std::string& path) {
  const std::filesystem::path p(path);
  return (p.parent_path() /
          fmt::format(".{}.tmp.{}{}", p.stem().string(), ::getpid(), p.extension().string()))
      .string();
}

void commit(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw RunError(fmt::format("{}: cannot be written: {}", path, ec.message()));
  }
}

}  // namespace

std::uint8_t encode_srgb8(float linear) {
  const float v = std::clamp(linear, 0.f, 1.f);  // NaN is not expected; clamp maps it to 0
  const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
  return std::uint8_t(std::lround(s * 255.f));
}

float decode_srgb8(std::uint8_t code) {
  const float s = code / 255.f;
  return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

void check_output_path(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext.empty())
    throw InputError(
        fmt::format("{}: the output needs an extension (.png, .exr, .tif, .jpg)", path));
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw InputError(fmt::format("{}: cannot write images of type '{}'", path, ext));
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
    throw InputError(fmt::format("{}: directory '{}' does not exist", path, dir.string()));
}

void write_image(const Image& image, const std::string& path) {
  const std::string ext = lower_extension(path);
  const std::string tmp = temporary_beside(path);
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw RunError(fmt::format("{}: cannot write images of type '{}'", path, ext));
  const bool linear = is_float_format(ext);
  OIIO::ImageSpec spec(image.width, image.height, 3,
                       linear ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", linear ? "linear" : "sRGB");
  spec.attribute("Software", "shadelab");
  bool ok = out->open(tmp, spec);
  if (ok) {
    if (linear) {
      ok = out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
    } else {
      std::vector<std::uint8_t> bytes(image.pixels.size() * 3);
      for (std::size_t i = 0; i < image.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) bytes[3 * i + c] = encode_srgb8(image.pixels[i][c]);
      ok = out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    }
    ok = out->close() && ok;
  }
  if (!ok) {
    const std::string why = out->geterror();
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw RunError(fmt::format("{}: cannot be written: {}", path, why));
  }
  commit(tmp, path);
}

Image read_image(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw InputError(fmt::format("{}: cannot be read: {}", path, OIIO::geterror()));
  const OIIO::ImageSpec& spec = in->spec();
  const int channels = spec.nchannels;
  Image image(spec.width, spec.height);
  const bool encoded = spec.format.basetype == OIIO::TypeDesc::UINT8;
  std::vector<float> data(std::size_t(spec.width) * spec.height * channels);
  if (encoded) {
    std::vector<std::uint8_t> bytes(data.size());
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, bytes.data()))
      throw InputError(fmt::format("{}: cannot be read: {}", path, in->geterror()));
    for (std::size_t i = 0; i < bytes.size(); ++i) data[i] = decode_srgb8(bytes[i]);
  } else if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, data.data())) {
    throw InputError(fmt::format("{}: cannot be read: {}", path, in->geterror()));
  }
  for (std::size_t i = 0; i < image.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) image.pixels[i][c] = data[i * channels + std::min(c, channels - 1)];
  return image;
}

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = temporary_beside(path);
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw RunError(fmt::format("{}: cannot be written", path));
    }
  }
  commit(tmp, path);
}

}  // namespace shadelab
