// The OFF reader: `OFF`, then `nverts nfaces nedges`, the vertices, then faces `k i0 … ik-1`.
// '#' starts a comment. Geomview's variants of the keyword, [ST][C][N]OFF, say what follows each
// vertex's position: with N its normal (read), then with C its colour and with ST its texture
// coordinates (ignored, as a face's colour is); 4OFF, nOFF and binary OFF are refused by name.
// Sizes in the header are checked against the file before anything is allocated, so a lying header
// costs nothing. A file over 1 MiB is read a piece a thread. Hand-written rather than Assimp's: the
// line and face in every error are the feature.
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
    return parse(token(), out);
  }
  // A word as a number: all of it.
  template <class T>
  static bool parse(std::string_view t, T& out) {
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

// Three numbers as a float vector, or false: absent, not numbers, or not finite as floats.
bool read_vec3(LineReader& in, glm::vec3& out, bool& finite) {
  glm::dvec3 p;
  if (!in.number(p.x) || !in.number(p.y) || !in.number(p.z)) return false;
  out = glm::vec3(p);
  finite = std::isfinite(out.x) && std::isfinite(out.y) && std::isfinite(out.z);
  return true;
}

// Reads the content lines of piece k, numbered from `first` (the body's content lines before
// it): the first nv are vertices (into `positions`, and their normals into `normals` when the
// file has them), the next nf faces; the rest is ignored.
void read_piece(LineReader& in, std::size_t first, std::uint64_t nv, std::uint64_t nf,
                std::vector<glm::vec3>& positions, std::vector<glm::vec3>* normals,
                OffPiece& piece) {
  for (std::size_t c = first; c < nv + nf && in.next(); ++c) {
    if (c < nv) {
      bool finite = true;
      if (!read_vec3(in, positions[c], finite))
        in.fail(fmt::format("vertex {}: expected three numbers", c));
      if (!finite) in.fail(fmt::format("vertex {}: coordinate is not finite", c));
      if (normals) {
        if (!read_vec3(in, (*normals)[c], finite))
          in.fail(
              fmt::format("vertex {}: expected a normal, three numbers after the position "
                          "(the file is NOFF)",
                          c));
        if (!finite) in.fail(fmt::format("vertex {}: normal is not finite", c));
      }
      continue;  // extra columns (colours, texture coordinates) are ignored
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

// The file's keyword, [ST][C][N][4][n]OFF: whether its vertices carry normals (N). Fails for
// anything else, and for the 4-D and n-dimensional forms.
bool read_keyword(LineReader& in) {
  const std::string_view word = in.token();
  std::string_view w = word;
  const auto take = [&](std::string_view prefix) {
    const bool has = w.substr(0, prefix.size()) == prefix;
    if (has) w.remove_prefix(prefix.size());
    return has;
  };
  take("ST"), take("C");
  const bool normals = take("N");
  const bool four = take("4"), dimension = take("n");
  if (w != "OFF")
    in.fail("not an OFF file (it must start with 'OFF', or a variant such as 'COFF' or 'NOFF')");
  if (four || dimension)
    in.fail(fmt::format("'{}': {} vertices; shadelab reads three-dimensional OFF ([ST][C][N]OFF)",
                        word, four ? "four-dimensional (homogeneous)" : "n-dimensional"));
  return normals;
}

}  // namespace

Mesh read_off(const std::string& text, const std::string& name) {
  LineReader in(text, name);
  if (!in.next()) throw InputError(fmt::format("{}: empty file", name));
  const bool with_normals = read_keyword(in);

  // The counts may follow the keyword on the same line.
  std::uint64_t nv = 0, nf = 0, ne = 0;
  const std::string_view after = in.token();
  if (after == "BINARY") in.fail("binary OFF is not read: write the file as text");
  if (after.empty() || !LineReader::parse(after, nv)) {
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
  if (with_normals) mesh.normals.resize(nv);  // one a vertex: normal_corners stays empty
  parallel_pieces(n, [&](std::size_t k) {
    LineReader piece(text, name, starts[k], starts[k + 1], first_line[k]);
    OffPiece faces;
    read_piece(piece, first_content[k], nv, nf, mesh.positions,
               with_normals ? &mesh.normals : nullptr, faces);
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
