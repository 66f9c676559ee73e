// The OFF reader: `OFF`, then `nverts nfaces nedges`, the vertices, then faces `k i0 … ik-1`.
// '#' starts a comment. Sizes in the header are checked against the file before anything is
// allocated, so a lying header costs nothing. Hand-written rather than Assimp's: the line and
// face in every error are the feature.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "shadelab/error.h"
#include "shadelab/mesh.h"

namespace shadelab::detail {

namespace {

// The fewest bytes a vertex line ("0 0 0\n") and a triangle line ("3 0 1 2\n") can take.
constexpr std::size_t kMinVertexBytes = 6;
constexpr std::size_t kMinFaceBytes = 8;
// A polygon with more corners than this is not a mesh face but a corrupt file.
constexpr std::uint64_t kMaxFaceCorners = 1u << 16;

class LineReader {
 public:
  LineReader(const std::string& text, const std::string& name) : text_(text), name_(name) {}

  // Advances to the next line that holds something besides white space and comments.
  bool next() {
    while (pos_ < text_.size()) {
      const std::size_t end = std::min(text_.find('\n', pos_), text_.size());
      std::string_view line(text_.data() + pos_, end - pos_);
      pos_ = end + 1;
      ++line_no_;
      if (auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
      if (line.find_first_not_of(" \t\r") != std::string_view::npos) {
        line_ = line;
        return true;
      }
    }
    return false;
  }

  std::string_view token() {
    const std::size_t b = line_.find_first_not_of(" \t\r");
    if (b == std::string_view::npos) return {};
    const std::size_t e = std::min(line_.find_first_of(" \t\r", b), line_.size());
    std::string_view t = line_.substr(b, e - b);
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

 private:
  const std::string& text_;
  const std::string& name_;
  std::size_t pos_ = 0;
  std::size_t line_no_ = 0;
  std::string_view line_;
};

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

  Mesh mesh;
  mesh.positions.reserve(nv);
  for (std::uint64_t i = 0; i < nv; ++i) {
    if (!in.next()) in.fail(fmt::format("file ends after {} of {} vertices", i, nv));
    glm::dvec3 p;
    if (!in.number(p.x) || !in.number(p.y) || !in.number(p.z))
      in.fail(fmt::format("vertex {}: expected three numbers", i));
    const glm::vec3 pf(p);
    if (!std::isfinite(pf.x) || !std::isfinite(pf.y) || !std::isfinite(pf.z))
      in.fail(fmt::format("vertex {}: coordinate is not finite", i));
    mesh.positions.push_back(pf);  // extra columns (colours) are ignored
  }

  mesh.triangles.reserve(nf);
  mesh.polygons.reserve(nf);
  std::vector<std::uint32_t> corners;
  for (std::uint64_t f = 0; f < nf; ++f) {
    if (!in.next()) in.fail(fmt::format("file ends after {} of {} faces", f, nf));
    std::uint64_t k = 0;
    if (!in.number(k)) in.fail(fmt::format("face {}: expected a vertex count", f));
    if (k < 3 || k > kMaxFaceCorners)
      in.fail(fmt::format("face {}: {} vertices (a face needs 3 to {})", f, k, kMaxFaceCorners));
    corners.resize(k);
    for (std::uint64_t j = 0; j < k; ++j) {
      std::int64_t idx = 0;
      if (!in.number(idx)) in.fail(fmt::format("face {}: expected {} vertex indices", f, k));
      if (idx < 0 || std::uint64_t(idx) >= nv)
        in.fail(
            fmt::format("face {}: index {} out of range (the mesh has {} vertices)", f, idx, nv));
      corners[j] = std::uint32_t(idx);
    }
    mesh.add_polygon(corners.data(), corners.size());  // extra columns (colours) are ignored
  }
  return mesh;
}

}  // namespace shadelab::detail
