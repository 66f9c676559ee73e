#include "image/texture_io.h"

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <mutex>

#include <jpeglib.h>
#include <png.h>

#include <fmt/format.h>

#include "base/input.h"
#include "image/image_codec.h"
#include "image/output.h"
#include "shadelab/error.h"
#include "shadelab/image.h"

namespace shadelab {

namespace {

// A texture's files are read at most this large (as meshes are).
constexpr std::uint64_t kMaxTextureFileBytes = std::uint64_t(4) << 30;

// code → linear tables: 8-bit sRGB (decode_srgb8 itself, so that a texel is the value the
// image module's path gave), 16-bit sRGB, and both depths linear.
const float* decode_table(int bits, bool linear) {
  static std::once_flag once;
  static std::vector<float> srgb8(256), linear8(256), srgb16(65536), linear16(65536);
  std::call_once(once, [] {
    for (int i = 0; i < 256; ++i) srgb8[i] = decode_srgb8(std::uint8_t(i)), linear8[i] = i / 255.f;
    for (int i = 0; i < 65536; ++i) {
      srgb16[i] = decode_srgb(i / 65535.f);
      linear16[i] = i / 65535.f;
    }
  });
  if (bits == 8) return linear ? linear8.data() : srgb8.data();
  return linear ? linear16.data() : srgb16.data();
}

std::string over_budget(const std::string& where, std::uint64_t width, std::uint64_t height,
                        std::uint64_t total, std::uint64_t limit) {
  return fmt::format(
      "{}: {}×{}, brings the scene's textures to {:.2f} GiB, more than the {:.2f} GiB a scene "
      "may keep",
      where, width, height, double(total) / double(1 << 30), double(limit) / double(1 << 30));
}

// The header's size against the limits, before anything is allocated; charges the budget.
void admit(const std::string& where, std::uint64_t width, std::uint64_t height, int channels,
           int bytes_per_sample, TextureBudget& budget) {
  if (width == 0 || height == 0) throw InputError(fmt::format("{}: has no pixels", where));
  const std::uint64_t samples = width * height * std::uint64_t(channels);
  if (width > (std::uint64_t(1) << 31) || height > (std::uint64_t(1) << 31) ||
      samples > kMaxTextureSamples)
    throw InputError(fmt::format(
        "{}: is {}×{} with {} channel{}: {:.3g} samples, more than the {:.3g} a texture may have",
        where, width, height, channels, channels == 1 ? "" : "s", double(samples),
        double(kMaxTextureSamples)));
  const std::uint64_t bytes = samples * std::uint64_t(bytes_per_sample);
  if (budget.shared) {
    std::uint64_t together = budget.shared->load();
    do {
      if (together + bytes > budget.limit)
        throw InputError(over_budget(where, width, height, together + bytes, budget.limit));
    } while (!budget.shared->compare_exchange_weak(together, together + bytes));
  } else if (budget.used + bytes > budget.limit) {
    throw InputError(over_budget(where, width, height, budget.used + bytes, budget.limit));
  }
  budget.used += bytes;
}

// ---- PNG (libpng). Its errors unwind by longjmp, so the function that calls setjmp holds
// nothing with a destructor: the texture it fills belongs to its caller.

struct PngSource {
  const unsigned char* data;
  std::size_t size, at;
  char message[200];
};

void png_read_bytes(png_structp png, png_bytep out, png_size_t n) {
  auto* s = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > s->size - s->at) png_error(png, "the file ends early");
  std::memcpy(out, s->data + s->at, n);
  s->at += n;
}

void png_fail(png_structp png, png_const_charp message) {
  auto* s = static_cast<PngSource*>(png_get_error_ptr(png));
  std::snprintf(s->message, sizeof s->message, "%s", message ? message : "corrupt");
  png_longjmp(png, 1);
}

void png_ignore_warning(png_structp, png_const_charp) {}  // a warning is no error, nor printed

struct PngHeader {
  png_uint_32 width = 0, height = 0;
  int bits = 8, channels = 3;
  bool linear = false;
};

// Reads the header, then (once `admit` accepts it) the rows into `t`. Returns "" or why not;
// `admit` reports a refusal by throwing, which is caught here before any longjmp can happen.
std::string decode_png(PngSource& src, Texture& t, const std::string& where,
                       TextureBudget& budget, std::string& refused) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &src, png_fail,
                                           png_ignore_warning);
  if (!png) return "out of memory";
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return "out of memory";
  }
  // Set before setjmp, read after a longjmp: volatile.
  volatile bool header_read = false;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return header_read ? fmt::format("corrupt data: {}", src.message) : std::string(src.message);
  }
  png_set_read_fn(png, &src, png_read_bytes);
  png_set_user_limits(png, 0x7fffffff, 0x7fffffff);
  png_read_info(png, info);
  PngHeader h;
  int depth = 0, colour = 0, interlace = 0;
  png_get_IHDR(png, info, &h.width, &h.height, &depth, &colour, &interlace, nullptr, nullptr);
  h.channels = (colour & PNG_COLOR_MASK_COLOR) ? 3 : 1;
  h.bits = depth == 16 ? 16 : 8;
  // Linear only where the file says so: a gAMA of 1.0 and no sRGB or ICC chunk.
  png_fixed_point gamma = 0;
  if (!png_get_valid(png, info, PNG_INFO_sRGB) && !png_get_valid(png, info, PNG_INFO_iCCP) &&
      png_get_gAMA_fixed(png, info, &gamma))
    h.linear = gamma >= 99000 && gamma <= 101000;
  // The size is admitted (or refused) outside libpng's longjmp.
  try {
    admit(where, h.width, h.height, h.channels, h.bits / 8, budget);
  } catch (const InputError& e) {
    refused = e.what();
    png_destroy_read_struct(&png, &info, nullptr);
    return "refused";
  }
  header_read = true;
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (colour & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
  if (depth == 16) png_set_swap(png);  // PNG's 16-bit samples are big-endian
  const int passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  t.width = int(h.width), t.height = int(h.height), t.channels = h.channels;
  t.decode = decode_table(h.bits, h.linear);
  const std::size_t row = std::size_t(h.width) * std::size_t(h.channels);
  if (png_get_rowbytes(png, info) != row * std::size_t(h.bits / 8)) png_error(png, "unexpected row size");
  const std::size_t n = row * h.height;
  if (h.bits == 8) t.codes8.resize(n); else t.codes16.resize(n);
  unsigned char* base = h.bits == 8 ? t.codes8.data()
                                    : reinterpret_cast<unsigned char*>(t.codes16.data());
  const std::size_t stride = row * std::size_t(h.bits / 8);
  for (int pass = 0; pass < passes; ++pass)
    for (png_uint_32 y = 0; y < h.height; ++y) png_read_row(png, base + y * stride, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return "";
}

// ---- JPEG (libjpeg-turbo), likewise by longjmp.

struct JpegError {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void jpeg_fail(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}

void jpeg_quiet(j_common_ptr) {}  // warnings (corrupt data it can read past) are not printed

std::string decode_jpeg(const std::string& bytes, Texture& t, const std::string& where,
                        TextureBudget& budget, std::string& refused) {
  jpeg_decompress_struct cinfo;
  JpegError err;
  cinfo.err = jpeg_std_error(&err.manager);
  err.manager.error_exit = jpeg_fail;
  err.manager.output_message = jpeg_quiet;
  volatile bool header_read = false;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return header_read ? fmt::format("corrupt data: {}", err.message) : std::string(err.message);
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(bytes.data()),
               static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&cinfo, TRUE);
  if (cinfo.jpeg_color_space == JCS_CMYK || cinfo.jpeg_color_space == JCS_YCCK) {
    std::snprintf(err.message, sizeof err.message, "a CMYK JPEG, which shadelab does not read");
    std::longjmp(err.jump, 1);
  }
  const int channels = cinfo.jpeg_color_space == JCS_GRAYSCALE ? 1 : 3;
  try {
    admit(where, cinfo.image_width, cinfo.image_height, channels, 1, budget);
  } catch (const InputError& e) {
    refused = e.what();
    jpeg_destroy_decompress(&cinfo);
    return "refused";
  }
  header_read = true;
  cinfo.out_color_space = channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
  // A progressive file's coefficients are bounded too: twice the image, and some.
  cinfo.mem->max_memory_to_use =
      long(std::min<std::uint64_t>(2 * std::uint64_t(cinfo.image_width) * cinfo.image_height *
                                           channels + (std::uint64_t(64) << 20),
                                   std::uint64_t(1) << 40));
  jpeg_start_decompress(&cinfo);
  t.width = int(cinfo.output_width), t.height = int(cinfo.output_height), t.channels = channels;
  t.decode = decode_table(8, false);
  const std::size_t stride = std::size_t(t.width) * std::size_t(channels);
  t.codes8.resize(stride * std::size_t(t.height));
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = t.codes8.data() + stride * cinfo.output_scanline;
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return "";
}

bool is_png(const std::string& b) { return b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0; }
bool is_jpeg(const std::string& b) { return b.size() >= 3 && b.compare(0, 3, "\xff\xd8\xff") == 0; }

std::shared_ptr<const Texture> decode_known(const std::string& bytes, const std::string& where,
                                            TextureBudget& budget) {
  auto t = std::make_shared<Texture>();
  std::string refused, why;
  if (is_png(bytes)) {
    PngSource src{reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), 0, {}};
    why = decode_png(src, *t, where, budget, refused);
  } else {
    why = decode_jpeg(bytes, *t, where, budget, refused);
  }
  if (!refused.empty()) throw TextureLimitError(refused);
  if (!why.empty())
    throw InputError(fmt::format("{}: cannot be decoded ({}): {}", where,
                                 is_png(bytes) ? "PNG" : "JPEG", printable(why)));
  return t;
}

}  // namespace

std::shared_ptr<const Texture> decode_texture(const std::string& bytes, const std::string& where,
                                              TextureBudget& budget) {
  if (bytes.empty()) throw InputError(fmt::format("{}: is empty", where));
  if (!is_png(bytes) && !is_jpeg(bytes))
    throw InputError(fmt::format("{}: is neither a PNG nor a JPEG image", where));
  return decode_known(bytes, where, budget);
}

std::shared_ptr<const Texture> read_texture_in_process(const std::string& path,
                                                       const std::string& where,
                                                       TextureBudget& budget) {
  const std::string bytes = read_regular_file(path, where, kMaxTextureFileBytes, "a texture");
  return is_png(bytes) || is_jpeg(bytes) ? decode_known(bytes, where, budget) : nullptr;
}

void charge_texture(const Texture& t, std::uint64_t bytes, const std::string& where,
                    TextureBudget& budget) {
  if (budget.used + bytes > budget.limit)
    throw TextureLimitError(over_budget(where, std::uint64_t(t.width), std::uint64_t(t.height),
                                        budget.used + bytes, budget.limit));
  budget.used += bytes;
}

std::shared_ptr<const Texture> read_texture(const std::string& path, const std::string& where,
                                            TextureBudget& budget) {
  const std::string bytes = read_regular_file(path, where, kMaxTextureFileBytes, "a texture");
  if (is_png(bytes) || is_jpeg(bytes)) return decode_known(bytes, where, budget);
  // Another format: the image module reads it, its header admitted before its pixels.
  std::string refused;
  const auto accept = [&](int width, int height, int channels, int bytes_per_sample) {
    try {
      admit(where, std::uint64_t(std::max(width, 0)), std::uint64_t(std::max(height, 0)),
            channels, bytes_per_sample, budget);
      return true;
    } catch (const InputError& e) {
      refused = e.what();
      return false;
    }
  };
  ImageCodec::Decoded d;
  std::string why;
  const std::string printed = capture_stderr([&] { why = read_decoded(path, d, accept); });
  if (!refused.empty()) throw TextureLimitError(refused);
  if (!why.empty())
    throw InputError(fmt::format("{}: cannot be read: {}{}", where, printable(why),
                                 printed.empty() ? "" : " (" + printable(printed) + ")"));
  auto t = std::make_shared<Texture>();
  t->width = d.width, t->height = d.height, t->channels = d.channels;
  if (d.bits == 8) {
    t->codes8.assign(d.codes.begin(), d.codes.end());
    t->decode = decode_table(8, d.linear);
  } else if (d.bits == 16) {
    t->codes16.assign(d.codes16.begin(), d.codes16.end());
    t->decode = decode_table(16, d.linear);
  } else {
    t->values.assign(d.values.begin(), d.values.end());
  }
  return t;
}

}  // namespace shadelab
