// What the text mesh readers (OBJ, OFF) share: their limit on a face's corners, and reading a
// large file a piece a thread — cut at line ends, each piece parsed alone, its exceptions kept
// for the caller (parallel_pieces, base/parallel.h).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <vector>

#include "base/parallel.h"

namespace shadelab::detail {

// A polygon with more corners than this is not a mesh face but a corrupt file.
inline constexpr std::uint64_t kMaxFaceCorners = 1u << 16;
// A file of more than this many bytes is read a piece a thread.
inline constexpr std::size_t kParallelBytes = std::size_t(1) << 20;

// Where the pieces of text[begin, size) begin, one a thread for a file over kParallelBytes (one
// piece else): each after a newline that no '\' continues (OBJ's continuation; in OFF such a
// cut is as good as another). The last entry is text.size().
inline std::vector<std::size_t> piece_starts(const std::string& text, std::size_t begin = 0) {
  const int pieces = text.size() > kParallelBytes ? default_threads() : 1;
  std::vector<std::size_t> starts{begin};
  const std::size_t body = text.size() - begin;
  for (int k = 1; k < pieces; ++k) {
    std::size_t at = std::max(starts.back(), begin + body * std::size_t(k) / std::size_t(pieces));
    for (;;) {
      at = text.find('\n', at);
      if (at == std::string::npos) break;
      const bool continued = (at > 0 && text[at - 1] == '\\') ||
                             (at > 1 && text[at - 1] == '\r' && text[at - 2] == '\\');
      ++at;
      if (!continued) break;
    }
    if (at == std::string::npos || at >= text.size()) break;
    if (at > starts.back()) starts.push_back(at);
  }
  starts.push_back(text.size());
  return starts;
}

}  // namespace shadelab::detail
