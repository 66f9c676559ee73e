// Images: linear RGB floats in memory; written and read through OpenImageIO — in a module of its
// own, loaded on first use (src/image/image_codec.h) — and never half-written.
#pragma once

#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/allocator.h"

namespace shadelab {

class OutputFile;

struct Image {
  int width = 0, height = 0;
  AlignedVector<glm::vec3> pixels;  // row 0 at the top

  Image() = default;
  Image(int w, int h, glm::vec3 fill = glm::vec3(0.f))
      : width(w), height(h), pixels(std::size_t(w) * h, fill) {}
  // Pixels with no value yet, no page touched: for a frame that writes every one.
  static Image uninitialized(int w, int h) {
    Image im;
    im.width = w, im.height = h;
    im.pixels.resize(std::size_t(w) * h);
    return im;
  }
  glm::vec3& at(int x, int y) { return pixels[std::size_t(y) * width + x]; }
  const glm::vec3& at(int x, int y) const { return pixels[std::size_t(y) * width + x]; }
};

// Linear [0, 1] → 8-bit sRGB (clamped, rounded to nearest): 0.5 → 188.
std::uint8_t encode_srgb8(float linear);
// The same codes for n values at once, from a table (no pow a value): the code steps where the
// formula's does, at thresholds found from encode_srgb8 itself, one at most in each of the
// table's buckets (a test holds the two equal on every float from 2⁻¹³ to 1).
void encode_srgb8(const float* linear, std::uint8_t* codes, std::size_t n);
// sRGB-encoded values in [0, 1] (an 8-bit code / 255, a 16-bit one / 65535) to linear.
float decode_srgb(float encoded);
float decode_srgb8(std::uint8_t code);

// Throws InputError when `path` cannot take an image: an extension OpenImageIO cannot write,
// or a path check_output_file() refuses. Called before rendering, so no time is wasted. The
// extensions of writable_without_loading() are taken without loading the image module.
void check_output_path(const std::string& path, const std::string& flag = "");
const std::vector<std::string>& writable_without_loading();

// How images are written. png_compression: zlib's level for PNG, 0 (none) to 9 (smallest);
// the default is chosen by measurement (docs/performance.md, "Time to image").
struct WriteOptions {
  static constexpr int kDefaultPngCompression = 2;
  int png_compression = kDefaultPngCompression;
};

// Writes `image` into `file` (not yet committed) by the extension of its path: .png/.jpg/.tif
// are sRGB-encoded 8-bit (tagged sRGB); .exr is linear 32-bit float, unclamped. No time stamp
// unless SOURCE_DATE_EPOCH is set, so the same image gives the same bytes. Throws RunError.
void write_image(const Image& image, OutputFile& file, const WriteOptions& options = {});

// The same through a new OutputFile, committed: the old file at `path` stays until the new one
// is complete and on the disk. Throws RunError.
void write_image(const Image& image, const std::string& path, const WriteOptions& options = {});

// Reads an image as linear RGB (8-bit files are decoded from sRGB). Throws InputError.
Image read_image(const std::string& path);

}  // namespace shadelab
