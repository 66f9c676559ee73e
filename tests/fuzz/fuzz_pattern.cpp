// Frame patterns (`-o f_%04d.png`) and frame ranges (`--frames 3:7`): the pattern's field found
// and expanded for any frame, and a range parsed against any frame count, from arbitrary text.
// The input's first 4 bytes choose the frame and the count; the rest is split at the first
// newline into the pattern and the range.
#include <cstdint>
#include <cstring>
#include <string>

#include "fuzz_util.h"
#include "scene/animation.h"
#include "shadelab/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace shadelab;
  if (size < 4) return 0;
  std::int16_t frame = 0, frames = 1;
  std::memcpy(&frame, data, 2);
  std::memcpy(&frames, data + 2, 2);
  const std::string rest(reinterpret_cast<const char*>(data) + 4, size - 4);
  const std::size_t newline = rest.find('\n');
  const std::string pattern = rest.substr(0, newline);
  const std::string range = newline == std::string::npos ? "" : rest.substr(newline + 1);
  try {
    if (has_frame_field(pattern, "-o")) {
      const std::string file = frame_file(pattern, frame);
      if (file.find('%') != std::string::npos && pattern.find("%%") == std::string::npos)
        fuzz::unexpected("a frame field left in the expanded name");
    }
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), "-o");
  }
  try {
    const FrameRange r = parse_frame_range(range, frames < 1 ? 1 : frames);
    if (r.first > r.last || r.first < 0 || r.count() < 1) fuzz::unexpected("an empty range");
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), "--frames");
  } catch (const std::exception& e) {
    fuzz::unexpected(e.what());
  }
  return 0;
}
