// The image I/O modules' interface. OpenImageIO is linked into a module of its own
// (libshadelab-imageio.so, src/imageio/), which image.cpp loads with dlopen on first use: linking
// Debian's OpenImageIO into the program costs ~200 ms at every start (its 260 shared libraries'
// loading and constructors), which `--help`, `info` and bad-input errors would otherwise pay.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace shadelab {

struct ImageCodec {
  virtual ~ImageCodec() = default;

  // Whether OpenImageIO has a writer for the extension of `path`.
  virtual bool can_write(const std::string& path) const = 0;

  // RGB pixels, row 0 at the top: linear floats (written as 32-bit float) or sRGB bytes.
  struct Pixels {
    int width = 0, height = 0;
    bool linear = false;
    const void* data = nullptr;
    int png_compression = 2;  // zlib's level, 0–9, for a PNG (image.h WriteOptions)
    int threads = 1;          // the encoder's, where it has a pool of its own (OpenEXR's)
  };
  // Encodes `pixels` in the format of `path`'s extension: into `bytes` when in_memory, else to
  // the file `file_path`. Tags the colour space, "Software" and DateTime (empty: none). Returns
  // "" on success, else the writer's message ("" messages become "the encoder failed"); errno as
  // the writer left it.
  virtual std::string write(const std::string& path, const std::string& file_path, bool in_memory,
                            const Pixels& pixels, const std::string& date_time,
                            std::vector<unsigned char>& bytes) const = 0;

  // A decoded image: `channels` a pixel — 1 for a grey file (with or without alpha), else 3
  // (alpha is dropped, never multiplied in) — as 8-bit or 16-bit codes or floats (`bits` 8, 16
  // or 32). `linear`: the codes are linear (the file says so), else sRGB-encoded; floats are
  // linear.
  struct Decoded {
    int width = 0, height = 0, channels = 0, bits = 8;
    bool linear = false;
    std::vector<std::uint8_t> codes;
    std::vector<std::uint16_t> codes16;
    std::vector<float> values;
  };
  // Reads the header, asks `accept(width, height, channels, bytes a sample)` before allocating
  // anything, then the pixels. Returns "" on success, "refused" when accept said no, else why
  // the file cannot be read.
  using Accept = std::function<bool(int, int, int, int)>;
  virtual std::string read(const std::string& path, Decoded& out, const Accept& accept) const = 0;
};

}  // namespace shadelab

namespace shadelab {

// The image module, loaded on first use (image.cpp). Throws RunError when it cannot be loaded.
const ImageCodec& image_codec();

// The EXR module (libshadelab-exr.so: OpenEXR, ~4 ms to load against OpenImageIO's ~300), loaded
// on first use; it writes every .exr and reads those with R, G, B or Y channels.
const ImageCodec& exr_codec();

// ImageCodec::read of the codec for `path`: an .exr by the EXR module (libshadelab-exr.so,
// OpenEXR), and by the image module where that one cannot read it; anything else by the image
// module. Throws RunError when a module it needs cannot be loaded.
std::string read_decoded(const std::string& path, ImageCodec::Decoded& d,
                         const ImageCodec::Accept& accept);

// Runs `f` with the process's stderr (fd 2) sent to a buffer, and returns what was written
// there: a library's own messages (libpng's "libpng error: …") become part of shadelab's one
// line instead of lines of their own. For the loading thread, while no other thread prints.
std::string capture_stderr(const std::function<void()>& f);

}  // namespace shadelab

// The module's one entry point.
extern "C" const shadelab::ImageCodec* shadelab_image_codec_v1();
