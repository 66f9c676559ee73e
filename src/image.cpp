#include "shadelab/image.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include "shadelab/error.h"
#include "shadelab/output.h"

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

// No time stamp (an empty DateTime is omitted), unless SOURCE_DATE_EPOCH asks for one.
std::string image_date_time() {
  const char* epoch = std::getenv("SOURCE_DATE_EPOCH");
  if (!epoch || !*epoch) return "";
  char* end = nullptr;
  const long long t = std::strtoll(epoch, &end, 10);
  if (*end != '\0' || t < 0) return "";
  const std::time_t tt = std::time_t(t);
  std::tm utc{};
  gmtime_r(&tt, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y:%m:%d %H:%M:%S", &utc);
  return text;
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

void check_output_path(const std::string& path, const std::string& flag) {
  const std::string name = flag.empty() ? path : flag + " " + path;
  const std::string ext = lower_extension(path);
  if (ext.empty())
    throw InputError(
        fmt::format("{}: the output needs an extension (.png, .exr, .tif, .jpg)", name));
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw InputError(fmt::format("{}: cannot write images of type '{}'", name, ext));
  check_output_file(path, flag);
}

void write_image(const Image& image, OutputFile& file) {
  const std::string& path = file.path();
  const std::string ext = lower_extension(path);
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw RunError(fmt::format("{}: cannot write images of type '{}'", path, ext));
  const bool linear = is_float_format(ext);
  OIIO::ImageSpec spec(image.width, image.height, 3,
                       linear ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", linear ? "linear" : "sRGB");
  spec.attribute("Software", "shadelab");
  // TIFF and OpenEXR would stamp the current time: the same render gives the same bytes.
  spec.attribute("DateTime", image_date_time());
  // Encoded into memory, so that every byte reaches the file through OutputFile's checked
  // writes (OpenImageIO's PNG and JPEG writers ignore a failed write) — except TIFF, whose
  // writer cannot use a memory proxy in OpenImageIO 2.4 (it re-reads what it wrote; OpenImageIO
  // pull request 4300 fixes it) and reports its own write errors: it writes OutputFile's temporary
  // by name.
  const bool in_memory = ext != ".tif" && ext != ".tiff";
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  void* proxy_ptr = &proxy;
  if (in_memory) spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
  errno = 0;
  bool ok = out->open(in_memory ? path : file.temporary(), spec);
  if (ok) {
    if (linear) {
      ok = out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
    } else {
      std::vector<std::uint8_t> codes(image.pixels.size() * 3);
      for (std::size_t i = 0; i < image.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) codes[3 * i + c] = encode_srgb8(image.pixels[i][c]);
      ok = out->write_image(OIIO::TypeDesc::UINT8, codes.data());
    }
    ok = out->close() && ok;
  }
  if (!ok || (in_memory && bytes.empty())) {
    const int e = errno;
    std::string why = out->geterror();
    if (e == ENOSPC || e == EFBIG || e == EIO || e == EDQUOT) why = errno_text(e);  // the cause
    if (why.empty()) why = "the encoder failed";
    for (char& c : why)
      if (c == '\n') c = ' ';
    throw RunError(fmt::format("{}: cannot be written: {}", path, why));
  }
  if (in_memory)
    file.write(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void write_image(const Image& image, const std::string& path) {
  OutputFile file(path);
  write_image(image, file);
  file.commit();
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

}  // namespace shadelab
