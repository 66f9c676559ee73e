#include "image/png.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>

#include <zlib.h>

#include "base/parallel.h"

namespace shadelab {

namespace {

constexpr int kBytesPerPixel = 3;
constexpr int kStripRows = 32;               // rows deflated as one piece of the stream
constexpr std::size_t kWindow = 32768;       // deflate's window: a strip's dictionary

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  const std::uint8_t b[4] = {std::uint8_t(v >> 24), std::uint8_t(v >> 16), std::uint8_t(v >> 8),
                             std::uint8_t(v)};
  out.insert(out.end(), b, b + 4);
}

void put_chunk(std::vector<std::uint8_t>& out, const char type[4], const std::uint8_t* data,
               std::size_t n) {
  put_u32(out, std::uint32_t(n));
  const std::size_t at = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data, data + n);
  put_u32(out, std::uint32_t(crc32(0, out.data() + at, uInt(4 + n))));
}

void put_text(std::vector<std::uint8_t>& out, const std::string& key, const std::string& value) {
  std::vector<std::uint8_t> body(key.begin(), key.end());
  body.push_back(0);
  body.insert(body.end(), value.begin(), value.end());
  put_chunk(out, "tEXt", body.data(), body.size());
}

// The Paeth predictor, without branches (so that the filter loops vectorise).
inline int paeth(int a, int b, int c) {
  const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

inline int magnitude(int filtered) { return std::abs(int(std::int8_t(std::uint8_t(filtered)))); }

// One row filtered (its filter-type byte first) into `out`: the filter of the five whose bytes,
// read as signed, have the least absolute sum — the heuristic the PNG specification suggests.
// One pass sums all five, a second writes the chosen one. Level 0 stores rows unfiltered:
// filtering would only cost time.
void filter_row(const std::uint8_t* row, const std::uint8_t* above, std::size_t n, int level,
                std::uint8_t* out, std::vector<std::uint8_t>& zeros) {
  if (level == 0) {
    out[0] = 0;
    std::memcpy(out + 1, row, n);
    return;
  }
  if (!above) {  // the first row: the row above is zeros
    zeros.assign(n, 0);
    above = zeros.data();
  }
  // a: the byte a pixel to the left (0 for the first pixel), b: above, c: above and left.
  const auto left = [&](const std::uint8_t* r, std::size_t i) {
    return i >= std::size_t(kBytesPerPixel) ? int(r[i - kBytesPerPixel]) : 0;
  };
  int sum[5] = {0, 0, 0, 0, 0};
  int s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  for (std::size_t i = 0; i < std::size_t(kBytesPerPixel) && i < n; ++i) {
    const int x = row[i], b = above[i];
    s0 += magnitude(x), s1 += magnitude(x), s2 += magnitude(x - b);
    s3 += magnitude(x - (b >> 1)), s4 += magnitude(x - paeth(0, b, 0));
  }
#pragma omp simd reduction(+ : s0, s1, s2, s3, s4)
  for (std::size_t i = kBytesPerPixel; i < n; ++i) {
    const int x = row[i], a = row[i - kBytesPerPixel], b = above[i],
              c = above[i - kBytesPerPixel];
    s0 += magnitude(x);
    s1 += magnitude(x - a);
    s2 += magnitude(x - b);
    s3 += magnitude(x - ((a + b) >> 1));
    s4 += magnitude(x - paeth(a, b, c));
  }
  sum[0] = s0, sum[1] = s1, sum[2] = s2, sum[3] = s3, sum[4] = s4;
  int best = 0;
  for (int k = 1; k < 5; ++k)
    if (sum[k] < sum[best]) best = k;
  out[0] = std::uint8_t(best);
  std::uint8_t* f = out + 1;
  switch (best) {
    case 0:
      std::memcpy(f, row, n);
      break;
    case 1:
      for (std::size_t i = 0; i < n; ++i) f[i] = std::uint8_t(row[i] - left(row, i));
      break;
    case 2:
#pragma omp simd
      for (std::size_t i = 0; i < n; ++i) f[i] = std::uint8_t(row[i] - above[i]);
      break;
    case 3:
      for (std::size_t i = 0; i < n; ++i)
        f[i] = std::uint8_t(row[i] - ((left(row, i) + above[i]) >> 1));
      break;
    default:
      for (std::size_t i = 0; i < n; ++i)
        f[i] = std::uint8_t(row[i] - paeth(left(row, i), above[i], left(above, i)));
      break;
  }
}

// A thread's deflate stream (raw, no zlib header), kept from strip to strip: deflateReset
// keeps its ~300 KiB of tables, which deflateInit2 would allocate and clear anew for each.
class StripDeflater {
 public:
  explicit StripDeflater(int level) {
    if (deflateInit2(&z_, level, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
      throw std::runtime_error("zlib: deflateInit2 failed");
  }
  ~StripDeflater() { deflateEnd(&z_); }
  StripDeflater(const StripDeflater&) = delete;
  StripDeflater& operator=(const StripDeflater&) = delete;

  // A strip's filtered rows deflated after `dictionary` (the bytes before them): ended by a sync
  // flush so that the next strip's deflate stream continues it byte-aligned, or by the final
  // block for the last strip.
  std::vector<std::uint8_t> strip(const std::uint8_t* data, std::size_t n,
                                  const std::uint8_t* dictionary, std::size_t dict_n,
                                  bool last) {
    if (deflateReset(&z_) != Z_OK) throw std::runtime_error("zlib: deflateReset failed");
    if (dict_n > 0) deflateSetDictionary(&z_, dictionary, uInt(dict_n));
    // Into the thread's scratch, as large as the worst case, then copied out at its size: a
    // fresh worst-case buffer a strip was ~45 first-touched pages each (~8 µs a page here).
    const std::size_t bound = deflateBound(&z_, uLong(n)) + 16;
    if (scratch_.size() < bound) scratch_.resize(bound);
    z_.next_in = const_cast<Bytef*>(data);
    z_.avail_in = uInt(n);
    z_.next_out = scratch_.data();
    z_.avail_out = uInt(bound);
    const int r = deflate(&z_, last ? Z_FINISH : Z_SYNC_FLUSH);
    if (!(last ? r == Z_STREAM_END : r == Z_OK && z_.avail_in == 0))
      throw std::runtime_error("zlib: deflate failed");
    const auto end = scratch_.begin() + std::ptrdiff_t(z_.total_out);
    return std::vector<std::uint8_t>(scratch_.begin(), end);
  }

 private:
  z_stream z_{};
  std::vector<std::uint8_t> scratch_;
};

// The signature and the chunks before the image data: IHDR (8-bit RGB), sRGB and what the
// specification asks a writer of an sRGB chunk to add for older decoders, and the text.
std::vector<std::uint8_t> png_header(int width, int height, const std::string& date_time) {
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::uint8_t ihdr[13] = {};
  for (int i = 0; i < 4; ++i) {
    ihdr[i] = std::uint8_t(std::uint32_t(width) >> (24 - 8 * i));
    ihdr[4 + i] = std::uint8_t(std::uint32_t(height) >> (24 - 8 * i));
  }
  ihdr[8] = 8;  // bits a sample
  ihdr[9] = 2;  // RGB
  put_chunk(out, "IHDR", ihdr, sizeof ihdr);
  const std::uint8_t srgb[1] = {0};  // perceptual intent
  put_chunk(out, "sRGB", srgb, 1);
  // What the specification asks a writer of an sRGB chunk to add for older decoders: gamma
  // 1/2.2 and the sRGB primaries and white point, times 100000.
  std::vector<std::uint8_t> gama, chrm;
  put_u32(gama, 45455);
  for (std::uint32_t v : {31270u, 32900u, 64000u, 33000u, 30000u, 60000u, 15000u, 6000u})
    put_u32(chrm, v);
  put_chunk(out, "gAMA", gama.data(), gama.size());
  put_chunk(out, "cHRM", chrm.data(), chrm.size());
  put_text(out, "Software", "shadelab");
  if (!date_time.empty()) put_text(out, "DateTime", date_time);
  return out;
}

}  // namespace

std::vector<std::uint8_t> encode_png(const std::uint8_t* rgb, int width, int height, int level,
                                     const std::string& date_time) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("the image has no pixels");
  level = std::clamp(level, 0, 9);
  const std::size_t row_bytes = std::size_t(width) * kBytesPerPixel;
  const std::size_t filtered_row = row_bytes + 1;
  const int strips = (height + kStripRows - 1) / kStripRows;

  // Filtered rows, the zlib stream's content: every strip's rows at once, in parallel (and so
  // not zero-filled first: each row is first touched by the thread that filters it).
  const std::unique_ptr<std::uint8_t[]> filtered_rows(
      new std::uint8_t[filtered_row * std::size_t(height)]);
  std::uint8_t* const filtered = filtered_rows.get();
  std::vector<std::vector<std::uint8_t>> deflated(static_cast<std::size_t>(strips));
  std::vector<uLong> adler(static_cast<std::size_t>(strips));
  std::atomic<bool> failed{false};
  parallel_for(0, height, [&](std::ptrdiff_t y) {
    std::vector<std::uint8_t> zeros;  // the first row's row above
    filter_row(rgb + std::size_t(y) * row_bytes,
               y > 0 ? rgb + std::size_t(y - 1) * row_bytes : nullptr, row_bytes, level,
               filtered + std::size_t(y) * filtered_row, zeros);
  });
  std::vector<std::unique_ptr<StripDeflater>> deflaters(std::size_t(team_size(0)));
  parallel_for_dynamic(0, strips, [&](std::ptrdiff_t s, int thread) {
    const std::size_t first = std::size_t(s) * kStripRows * filtered_row;
    const std::size_t n =
        std::size_t(std::min(kStripRows, height - int(s) * kStripRows)) * filtered_row;
    const std::size_t dict_n = std::min(first, kWindow);
    adler[s] = adler32(adler32(0, nullptr, 0), filtered + first, uInt(n));
    try {
      std::unique_ptr<StripDeflater>& deflater = deflaters[std::size_t(thread)];
      if (!deflater) deflater = std::make_unique<StripDeflater>(level);
      deflated[s] = deflater->strip(filtered + first, n, filtered + first - dict_n,
                                    dict_n, s + 1 == strips);
    } catch (const std::exception&) {
      failed = true;
    }
  });
  if (failed) throw std::runtime_error("zlib: deflate failed");

  std::vector<std::uint8_t> out = png_header(width, height, date_time);

  // The zlib stream: its header (deflate, 32 KiB window, the level's class), the strips, and
  // the Adler-32 of all the filtered bytes, combined strip by strip.
  static constexpr std::uint8_t kLevelClass[10] = {0, 0, 1, 1, 1, 1, 2, 3, 3, 3};
  std::uint8_t header[2] = {0x78, std::uint8_t(kLevelClass[level] << 6)};
  header[1] = std::uint8_t(header[1] + (31 - (header[0] * 256 + header[1]) % 31) % 31);
  uLong checksum = adler32(0, nullptr, 0);
  for (int s = 0; s < strips; ++s) {
    const std::size_t n = std::size_t(std::min(kStripRows, height - s * kStripRows)) * filtered_row;
    checksum = adler32_combine(checksum, adler[s], z_off_t(n));
  }
  std::vector<std::uint8_t> idat(header, header + 2);
  std::size_t total = 2 + 4;
  for (const auto& d : deflated) total += d.size();
  idat.reserve(total);
  for (const auto& d : deflated) idat.insert(idat.end(), d.begin(), d.end());
  put_u32(idat, std::uint32_t(checksum));
  constexpr std::size_t kChunk = std::size_t(1) << 20;  // IDAT chunks of 1 MiB, as decoders expect
  for (std::size_t at = 0; at < idat.size(); at += kChunk)
    put_chunk(out, "IDAT", idat.data() + at, std::min(kChunk, idat.size() - at));
  put_chunk(out, "IEND", nullptr, 0);
  return out;
}

}  // namespace shadelab
