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
#include <limits>
#include <stdexcept>

#include <dlfcn.h>
#include <sys/mman.h>

#include <fmt/format.h>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "base/companion.h"
#include "base/input.h"
#include "base/parallel.h"
#include "image/image_codec.h"
#include "image/output.h"
#include "image/png.h"
#include "shadelab/error.h"

namespace shadelab {

namespace {

// A codec module, loaded once (image_codec.h); a RunError when it cannot be.
const ImageCodec* load_module(const char* file, const char* what, const char* variable,
                              const char* build_path, const char* entry_name) {
  const std::string path = find_companion(file, what, variable, build_path, false);
  void* module = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);  // kept for the process's life
  if (!module) throw RunError(fmt::format("{}: cannot be loaded: {}", path, ::dlerror()));
  using Entry = const ImageCodec* (*)();
  const auto entry = reinterpret_cast<Entry>(::dlsym(module, entry_name));
  if (!entry) throw RunError(fmt::format("{}: is not shadelab's {}", path, what));
  return entry();
}

#ifndef SHADELAB_IMAGEIO_BUILD_PATH
#define SHADELAB_IMAGEIO_BUILD_PATH nullptr
#endif
#ifndef SHADELAB_EXR_BUILD_PATH
#define SHADELAB_EXR_BUILD_PATH nullptr
#endif

const ImageCodec* load_codec() {
  return load_module("libshadelab-imageio.so", "image module", "SHADELAB_IMAGEIO",
                     SHADELAB_IMAGEIO_BUILD_PATH, "shadelab_image_codec_v1");
}

// Loaded by the first image read or written, on that thread. (Loading it in the background
// while a render prepares was tried: glibc's loader lock, held while OpenImageIO's constructors
// run, stalled the new OpenMP and Embree threads, and the bunny's prepare went from 0.05 to
// 0.37 s.)
const ImageCodec& codec() { return image_codec(); }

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

const ImageCodec& image_codec() {
  static const ImageCodec* const loaded = load_codec();
  return *loaded;
}

const ImageCodec& exr_codec() {
  static const ImageCodec* const loaded =
      load_module("libshadelab-exr.so", "EXR module", "SHADELAB_EXR", SHADELAB_EXR_BUILD_PATH,
                  "shadelab_exr_codec_v1");
  return *loaded;
}

std::string read_decoded(const std::string& path, ImageCodec::Decoded& d,
                         const ImageCodec::Accept& accept) {
  if (lower_extension(path) == ".exr") {
    const std::string why = exr_codec().read(path, d, accept);
    if (why.empty() || why == "refused") return why;
    d = ImageCodec::Decoded{};  // what OpenEXR does not read (or cannot), OpenImageIO may
  }
  return image_codec().read(path, d, accept);
}

std::string capture_stderr(const std::function<void()>& f) {
  std::fflush(stderr);
  const int sink = ::memfd_create("shadelab-stderr", MFD_CLOEXEC);
  const int saved = sink < 0 ? -1 : ::dup(STDERR_FILENO);
  if (saved < 0 || ::dup2(sink, STDERR_FILENO) < 0) {  // cannot capture: f prints as it would
    if (sink >= 0) ::close(sink);
    if (saved >= 0) ::close(saved);
    f();
    return "";
  }
  const auto restore = [&] {
    std::fflush(stderr);
    ::dup2(saved, STDERR_FILENO);
    ::close(saved);
  };
  try {
    f();
  } catch (...) {
    restore();
    ::close(sink);
    throw;
  }
  restore();
  std::string text;
  char buffer[4096];
  ::lseek(sink, 0, SEEK_SET);
  for (ssize_t n; (n = ::read(sink, buffer, sizeof buffer)) > 0 && text.size() < 65536;)
    text.append(buffer, std::size_t(n));
  ::close(sink);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

std::uint8_t encode_srgb8(float linear) {
  const float v = std::clamp(linear, 0.f, 1.f);  // NaN is not expected; clamp maps it to 0
  const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
  return std::uint8_t(std::lround(s * 255.f));
}

namespace {

// The table behind the many-value encode_srgb8: [2⁻¹³, 1) cut into buckets by a float's
// exponent and the top kMantissaBits of its mantissa; each bucket has the code at its first
// float and the first float (if any) where the code is one more. Below 2⁻¹³ every code is 0
// (12.92 · 255 · 2⁻¹³ < ½); from 1 up, 255. Buckets are narrower than the gaps between codes
// (the narrowest gap, near 1, is ~0.009 wide; a bucket there 2⁻⁸), so one step each is enough;
// building the table checks it.
//
// A bucket's floats share every bit above the low kLowBits, so the step is known by those bits
// alone, and one 32-bit entry holds a bucket: its code above bit kLowBits + 1, and below, the
// low bits of the step (2^kLowBits where the code does not change in the bucket, which no low
// bits reach). A value's code is then one load and integer compares, no pow: a loop of them
// vectorises (one gather a vector).
struct SrgbTable {
  static constexpr int kMinExponent = -13, kMantissaBits = 7, kLowBits = 23 - kMantissaBits;
  static constexpr int kBuckets = -kMinExponent << kMantissaBits;
  static constexpr std::uint32_t kLowMask = (1u << kLowBits) - 1, kStepMask = (2u << kLowBits) - 1;
  std::uint32_t entry[kBuckets];

  static std::uint32_t bits(float v) { return __builtin_bit_cast(std::uint32_t, v); }
  static float value(std::uint32_t b) { return __builtin_bit_cast(float, b); }
  static std::uint32_t first_bits(int bucket) {
    return bits(std::ldexp(1.f, kMinExponent)) + (std::uint32_t(bucket) << kLowBits);
  }

  SrgbTable() {
    for (int i = 0; i < kBuckets; ++i) {
      std::uint32_t lo = first_bits(i), hi = first_bits(i + 1) - 1;  // the bucket's floats
      const std::uint32_t base = encode_srgb8(value(lo));
      const int rise = int(encode_srgb8(value(hi))) - int(base);
      if (rise > 1) throw std::logic_error("sRGB table: a bucket holds two code steps");
      entry[i] = base << (kLowBits + 1) | (kLowMask + 1);  // no step
      if (rise == 0) continue;
      while (lo < hi) {  // the first float of the bucket with the higher code
        const std::uint32_t mid = lo + (hi - lo) / 2;
        if (encode_srgb8(value(mid)) > base)
          hi = mid;
        else
          lo = mid + 1;
      }
      entry[i] = base << (kLowBits + 1) | (lo & kLowMask);
    }
  }
};

const SrgbTable& srgb_table() {
  static const SrgbTable table;
  return table;
}

}  // namespace

namespace {

// The codes of n values in this thread. On a float's bits as a signed integer: every negative
// (and −0) is below the first bucket, every value from 1 up (+∞ too) at or above 1's bits, NaN
// above +∞'s.
void encode_run(const float* linear, std::uint8_t* codes, std::size_t n) {
  const std::uint32_t* entry = srgb_table().entry;
  const std::int32_t first = std::int32_t(SrgbTable::first_bits(0));
  const std::int32_t one = std::int32_t(SrgbTable::bits(1.f)), inf = 0x7f800000;
  static const std::uint8_t nan_code = encode_srgb8(std::numeric_limits<float>::quiet_NaN());
  std::size_t i = 0;
#if defined(__AVX2__)
  // Eight at a time with a hardware gather: GCC's own vectorisation of the loop below gathers
  // lane by lane, ~1.4× slower (measured: 1.10 against 0.77 ns a value, in L1).
  const __m256i v_first = _mm256_set1_epi32(first), v_last = _mm256_set1_epi32(one - 1);
  const __m256i v_below = _mm256_set1_epi32(first - 1), v_one = _mm256_set1_epi32(one);
  const __m256i low_mask = _mm256_set1_epi32(SrgbTable::kLowMask);
  const __m256i step_mask = _mm256_set1_epi32(SrgbTable::kStepMask);
  const __m256i abs_mask = _mm256_set1_epi32(0x7fffffff), v_inf = _mm256_set1_epi32(inf);
  const __m256i v_nan = _mm256_set1_epi32(nan_code), v_255 = _mm256_set1_epi32(255);
  for (; i + 8 <= n; i += 8) {
    const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(linear + i));
    const __m256i clamped = _mm256_min_epi32(_mm256_max_epi32(b, v_first), v_last);
    const __m256i bucket = _mm256_srli_epi32(_mm256_sub_epi32(clamped, v_first), SrgbTable::kLowBits);
    const __m256i e = _mm256_i32gather_epi32(reinterpret_cast<const int*>(entry), bucket, 4);
    const __m256i low = _mm256_and_si256(b, low_mask);
    const __m256i step = _mm256_and_si256(e, step_mask);
    // base + (low >= step): a true compare is −1
    const __m256i code = _mm256_sub_epi32(_mm256_srli_epi32(e, SrgbTable::kLowBits + 1),
                                          _mm256_xor_si256(_mm256_cmpgt_epi32(step, low),
                                                           _mm256_set1_epi32(-1)));
    const __m256i in_table = _mm256_and_si256(_mm256_cmpgt_epi32(b, v_below), _mm256_cmpgt_epi32(v_one, b));
    const __m256i is_nan = _mm256_cmpgt_epi32(_mm256_and_si256(b, abs_mask), v_inf);
    __m256i out = _mm256_and_si256(_mm256_cmpgt_epi32(b, v_last), v_255);  // from 1 up
    out = _mm256_blendv_epi8(out, v_nan, is_nan);
    out = _mm256_blendv_epi8(out, code, in_table);
    const __m128i words = _mm_packus_epi32(_mm256_castsi256_si128(out), _mm256_extracti128_si256(out, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(codes + i), _mm_packus_epi16(words, words));
  }
#endif
  using Bits = std::int32_t __attribute__((may_alias));
  const Bits* in = reinterpret_cast<const Bits*>(linear);
  for (; i < n; ++i) {
    const std::int32_t b = in[i];
    const bool in_table = b >= first && b < one;
    // Outside the table the lookup reads an end bucket (and is not used).
    const std::int32_t clamped = b < first ? first : b >= one ? one - 1 : b;
    const std::uint32_t e = entry[(clamped - first) >> SrgbTable::kLowBits];
    const std::uint32_t low = std::uint32_t(b) & SrgbTable::kLowMask;
    const std::uint32_t code = (e >> (SrgbTable::kLowBits + 1)) + (low >= (e & SrgbTable::kStepMask));
    const std::uint32_t magnitude = std::uint32_t(b) & 0x7fffffffu;
    codes[i] = std::uint8_t(in_table                         ? code
                            : magnitude > std::uint32_t(inf) ? nan_code
                            : b >= one                       ? 255u
                                                             : 0u);
  }
}

}  // namespace

void encode_srgb8(const float* linear, std::uint8_t* codes, std::size_t n) {
  constexpr std::size_t kPiece = std::size_t(1) << 14;
  if (n < 4 * kPiece) return encode_run(linear, codes, n);
  // Large arrays split between the threads.
  const std::ptrdiff_t pieces = std::ptrdiff_t((n + kPiece - 1) / kPiece);
  parallel_for(0, pieces, [&](std::ptrdiff_t p) {
    const std::size_t at = std::size_t(p) * kPiece;
    encode_run(linear + at, codes + at, std::min(n - at, kPiece));
  });
}

float decode_srgb(float s) {
  return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

float decode_srgb8(std::uint8_t code) { return decode_srgb(code / 255.f); }

const std::vector<std::string>& writable_without_loading() {
  static const std::vector<std::string> list = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".exr",
                                                ".hdr", ".bmp", ".tga", ".ppm", ".pnm"};
  return list;
}

void check_output_path(const std::string& path, const std::string& flag) {
  const std::string name = flag.empty() ? path : flag + " " + path;
  const std::string ext = lower_extension(path);
  if (ext.empty())
    throw InputError(
        fmt::format("{}: the output needs an extension (.png, .exr, .tif, .jpg)", name));
  const auto& known = writable_without_loading();
  if (std::find(known.begin(), known.end(), ext) == known.end() && !codec().can_write(path))
    throw InputError(fmt::format("{}: cannot write images of type '{}'", name, ext));
  check_output_file(path, flag);
}



void write_image(const Image& image, OutputFile& file, const WriteOptions& options) {
  const std::string& path = file.path();
  const std::string ext = lower_extension(path);
  if (ext == ".png") {  // the common case, written without loading the module (png.h)
    std::vector<std::uint8_t> codes(image.pixels.size() * 3);
    encode_srgb8(reinterpret_cast<const float*>(image.pixels.data()), codes.data(), codes.size());
    std::vector<std::uint8_t> bytes;
    try {
      bytes = encode_png(codes.data(), image.width, image.height, options.png_compression,
                         image_date_time());
    } catch (const std::exception& e) {
      throw RunError(fmt::format("{}: cannot be written: {}", path, e.what()));
    }
    file.write(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    return;
  }
  const ImageCodec& io = ext == ".exr" ? exr_codec() : codec();
  if (!io.can_write(path)) throw RunError(fmt::format("{}: cannot write images of type '{}'", path, ext));
  const bool linear = is_float_format(ext);
  // Encoded into memory, so that every byte reaches the file through OutputFile's checked
  // writes (OpenImageIO's PNG and JPEG writers ignore a failed write) — except TIFF, whose
  // writer cannot use a memory proxy in OpenImageIO 2.4 (it re-reads what it wrote; OpenImageIO
  // pull request 4300 fixes it) and reports its own write errors: it writes OutputFile's temporary
  // by name. TIFF and OpenEXR would stamp the current time: image_date_time() is empty unless
  // SOURCE_DATE_EPOCH asks for one, so the same render gives the same bytes.
  const bool in_memory = ext != ".tif" && ext != ".tiff";
  std::vector<std::uint8_t> codes;
  if (!linear) {
    codes.resize(image.pixels.size() * 3);
    encode_srgb8(reinterpret_cast<const float*>(image.pixels.data()), codes.data(), codes.size());
  }
  const ImageCodec::Pixels pixels{image.width, image.height, linear,
                                  linear ? static_cast<const void*>(image.pixels.data())
                                         : static_cast<const void*>(codes.data()),
                                  options.png_compression, team_size(0)};
  std::vector<unsigned char> bytes;
  errno = 0;
  std::string why = io.write(path, file.temporary(), in_memory, pixels, image_date_time(), bytes);
  if (!why.empty()) {
    const int e = errno;
    if (e == ENOSPC || e == EFBIG || e == EIO || e == EDQUOT) why = errno_text(e);  // the cause
    for (char& c : why)
      if (c == '\n') c = ' ';
    throw RunError(fmt::format("{}: cannot be written: {}", path, why));
  }
  if (in_memory)
    file.write(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void write_image(const Image& image, const std::string& path, const WriteOptions& options) {
  OutputFile file(path);
  write_image(image, file, options);
  file.commit();
}

Image read_image(const std::string& path) {
  ImageCodec::Decoded d;
  std::string why;
  const std::string printed = capture_stderr(
      [&] { why = read_decoded(path, d, [](int, int, int, int) { return true; }); });
  if (!why.empty())
    throw InputError(fmt::format("{}: cannot be read: {}{}", path, why,
                                 printed.empty() ? "" : " (" + printed + ")"));
  Image image(d.width, d.height);
  const int channels = d.channels;
  const std::size_t n = std::size_t(d.width) * d.height;
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const std::size_t at = i * channels + std::min(c, channels - 1);
      float v;
      if (d.bits == 8) {
        v = d.linear ? d.codes[at] / 255.f : decode_srgb8(d.codes[at]);
      } else if (d.bits == 16) {
        const float s = d.codes16[at] / 65535.f;
        v = d.linear ? s : decode_srgb(s);
      } else {
        v = d.values[at];
      }
      image.pixels[i][c] = v;
    }
  return image;
}

}  // namespace shadelab
