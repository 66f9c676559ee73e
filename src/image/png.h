// shadelab's own PNG writer (zlib only): the format a still is written in most often, encoded
// without loading the OpenImageIO module (image_codec.h), whose ~200 ms of loading would
// otherwise be most of a small still's time to image. Rows are filtered and deflated in strips
// of a fixed height, on every thread, each strip primed with the 32 KiB before it: the bytes
// depend on the pixels and the level only, never on the thread count.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace shadelab {

// An 8-bit RGB PNG of `width`×`height` pixels (`rgb`: rows top to bottom, 3 bytes a pixel) at
// zlib level `level` (0–9), tagged sRGB (sRGB, gAMA and cHRM chunks), with the text chunks
// Software = "shadelab" and, unless `date_time` is empty, DateTime = date_time.
std::vector<std::uint8_t> encode_png(const std::uint8_t* rgb, int width, int height, int level,
                                     const std::string& date_time);

}  // namespace shadelab
