// The OFF reader: `OFF`, then `nverts nfaces nedges`, the vertices, then faces `k i0 … ik-1`.
// '#' starts a comment. Sizes in the header are checked against the file before anything is
// allocated, so a lying header costs nothing. A file over 1 MiB is read a piece a thread.
// Hand-written rather than Assimp's: the line and face in every error are the feature.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "mesh/text_pieces.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"

namespace shadelab::detail {

namespace {

// The fewest bytes a vertex line ("0 0 0\n") and a triangle line ("3 0 1 2\n") can take.
constexpr std::size_t kMinVertexBytes = 6;
constexpr std::size_t kMinFaceBytes = 8;

// The white space between an OFF file's words.
inline bool space(char c) {
  return c == ' ' || c == '\t' || c == '\r';
}

class LineReader {
 public:
  // The lines of text[begin, end), numbered on from `lines_before`.
  LineReader(const std::string& text, const std::string& name, std::size_t begin = 0,
             std::size_t end = std::string::npos, std::size_t lines_before = 0)
      : text_(text), name_(name), pos_(begin), end_(std::min(end, text.size())),
        line_no_(lines_before) {}

  // Advances to the next line that holds something besides white space and comments.
  bool next() {
    while (pos_ < end_) {
      const std::size_t end = std::min(text_.find('\n', pos_), end_);
      std::string_view line(text_.data() + pos_, end - pos_);
      pos_ = end + 1;
      ++line_no_;
      if (auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
      if (std::find_if_not(line.begin(), line.end(), space) != line.end()) {
        line_ = line;
        return true;
      }
    }
    return false;
  }

  // The line's next word. (The set's find_first_of would search the set for every character.)
  std::string_view token() {
    std::size_t b = 0, e;
    while (b < line_.size() && space(line_[b])) ++b;
    for (e = b; e < line_.size() && !space(line_[e]);) ++e;
    const std::string_view t = line_.substr(b, e - b);
    line_ = line_.substr(e);
    return t;
  }

  template <class T>
  bool number(T& out) {
    const std::string_view t = token();
    if (t.empty()) return false;
    const char* first = t.data();
    if constexpr (std::is_floating_point_v<T>) {
      if (*first == '+') ++first;  // from_chars takes no leading '+'
    }
    auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), out);
    return ec == std::errc() && ptr == t.data() + t.size();
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(fmt::format("{}:{}: {}", name_, line_no_, what));
  }
  void expect_end(const char* what) {
    if (!token().empty()) fail(fmt::format("{}: unexpected extra values", what));
  }
  std::size_t pos() const { return pos_; }
  std::size_t line() const { return line_no_; }  // the lines read so far

 private:
  const std::string& text_;
  const std::string& name_;
  std::size_t pos_ = 0, end_ = 0;
  std::size_t line_no_ = 0;
  std::string_view line_;
};

// One piece of the body: its lines, its content lines (not blank, not comment), and the faces
// it holds (their corners, in order).
struct OffPiece {
  std::size_t lines = 0, content = 0;
  std::vector<std::uint32_t> corners, counts;
};

// Reads the content lines of piece k, numbered from `first` (the body's content lines before
// it): the first nv are vertices (into `positions`), the next nf faces; the rest is ignored.
void read_piece(LineReader& in, std::size_t first, std::uint64_t nv, std::uint64_t nf,
                std::vector<glm::vec3>& positions, OffPiece& piece) {
  for (std::size_t c = first; c < nv + nf && in.next(); ++c) {
    if (c < nv) {
      glm::dvec3 p;
      if (!in.number(p.x) || !in.number(p.y) || !in.number(p.z))
        in.fail(fmt::format("vertex {}: expected three numbers", c));
      const glm::vec3 pf(p);
      if (!std::isfinite(pf.x) || !std::isfinite(pf.y) || !std::isfinite(pf.z))
        in.fail(fmt::format("vertex {}: coordinate is not finite", c));
      positions[c] = pf;  // extra columns (colours) are ignored
      continue;
    }
    const std::uint64_t f = c - nv;
    std::uint64_t k = 0;
    if (!in.number(k)) in.fail(fmt::format("face {}: expected a vertex count", f));
    if (k < 3 || k > kMaxFaceCorners)
      in.fail(fmt::format("face {}: {} vertices (a face needs 3 to {})", f, k, kMaxFaceCorners));
    for (std::uint64_t j = 0; j < k; ++j) {
      std::int64_t idx = 0;
      if (!in.number(idx)) in.fail(fmt::format("face {}: expected {} vertex indices", f, k));
      if (idx < 0 || std::uint64_t(idx) >= nv)
        in.fail(
            fmt::format("face {}: index {} out of range (the mesh has {} vertices)", f, idx, nv));
      piece.corners.push_back(std::uint32_t(idx));
    }
    piece.counts.push_back(std::uint32_t(k));  // extra columns (colours) are ignored
  }
}

}  // namespace

Mesh read_off(const std::string& text, const std::string& name) {
  LineReader in(text, name);
  if (!in.next()) throw InputError(fmt::format("{}: empty file", name));
  const std::string_view magic = in.token();
  if (magic != "OFF") in.fail("not an OFF file (it must start with 'OFF')");

  // The counts may follow the magic word on the same line.
  std::uint64_t nv = 0, nf = 0, ne = 0;
  if (!in.number(nv)) {
    if (!in.next() || !in.number(nv)) in.fail("expected 'nverts nfaces nedges'");
  }
  if (!in.number(nf) || !in.number(ne)) in.fail("expected 'nverts nfaces nedges'");
  if (nv > text.size() / kMinVertexBytes || nf > text.size() / kMinFaceBytes ||
      nv * kMinVertexBytes + nf * kMinFaceBytes > text.size())
    in.fail(
        fmt::format("header declares {} vertices and {} faces, more than the file's {} bytes "
                    "can hold",
                    nv, nf, text.size()));

  // The body, a piece a thread when it is large: each piece's lines counted first, so that each
  // knows which of its lines are vertices and which faces, and numbers its errors' lines and
  // its vertices and faces as the whole file does; then each read.
  const std::vector<std::size_t> starts = piece_starts(text, in.pos());
  const std::size_t n = starts.size() - 1;
  std::vector<OffPiece> pieces(n);
  // (Each piece counts and reads into its own locals, moved into `pieces` when it is done: the
  // pieces' fields share cache lines, which two threads writing them would pass back and forth.)
  parallel_pieces(n, [&](std::size_t k) {
    LineReader count(text, name, starts[k], starts[k + 1]);
    std::size_t content = 0;
    while (count.next()) ++content;
    pieces[k].content = content, pieces[k].lines = count.line();
  });
  std::vector<std::size_t> first_content(n, 0), first_line(n, in.line());
  for (std::size_t k = 1; k < n; ++k) {
    first_content[k] = first_content[k - 1] + pieces[k - 1].content;
    first_line[k] = first_line[k - 1] + pieces[k - 1].lines;
  }
  Mesh mesh;
  mesh.positions.resize(nv);
  parallel_pieces(n, [&](std::size_t k) {
    LineReader piece(text, name, starts[k], starts[k + 1], first_line[k]);
    OffPiece faces;
    read_piece(piece, first_content[k], nv, nf, mesh.positions, faces);
    pieces[k].corners = std::move(faces.corners), pieces[k].counts = std::move(faces.counts);
  });
  const std::size_t content = first_content[n - 1] + pieces[n - 1].content;
  if (content < nv + nf) {
    // As the reader in one piece says it: at the file's last line.
    LineReader end(text, name, text.size(), text.size(), first_line[n - 1] + pieces[n - 1].lines);
    if (content < nv) end.fail(fmt::format("file ends after {} of {} vertices", content, nv));
    end.fail(fmt::format("file ends after {} of {} faces", content - nv, nf));
  }
  mesh.triangles.reserve(nf);
  mesh.polygons.reserve(nf);
  for (const OffPiece& p : pieces) {
    std::size_t at = 0;
    for (const std::uint32_t k : p.counts) {
      mesh.add_polygon(p.corners.data() + at, k);
      at += k;
    }
  }
  return mesh;
}

}  // namespace shadelab::detail
