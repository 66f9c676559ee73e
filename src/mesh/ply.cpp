// The PLY reader: ASCII, binary little- and big-endian. The header names elements and their
// properties; `vertex` gives x, y, z (and nx, ny, nz when all three are there), `face` a list
// `vertex_indices` (or `vertex_index`); every other property and element is read past. Element
// counts and list lengths are checked against the bytes left before anything is allocated, so a
// lying header costs nothing. Errors name the header's line, an ASCII body's line, or the
// element (`face 17: index 9 out of range`). Hand-written, as the OFF reader is, because the
// located errors and the speed are the feature: Assimp's PLY reader took 1.5 s and ~40 bytes of
// memory a byte of file for a 4M-triangle binary PLY that this reads at file speed.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "base/warnings.h"
#include "base/words.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"

namespace shadelab::detail {

namespace {

enum class Format { Ascii, Little, Big };
enum class Type { Int8, Uint8, Int16, Uint16, Int32, Uint32, Float32, Float64 };

// A polygon with more corners than this is not a mesh face but a corrupt file (as for OFF).
constexpr std::uint64_t kMaxFaceCorners = 1u << 16;

bool type_of(std::string_view name, Type& t) {
  static constexpr struct {
    const char* name;
    Type type;
  } kTypes[] = {{"char", Type::Int8},      {"int8", Type::Int8},       {"uchar", Type::Uint8},
                {"uint8", Type::Uint8},    {"short", Type::Int16},     {"int16", Type::Int16},
                {"ushort", Type::Uint16},  {"uint16", Type::Uint16},   {"int", Type::Int32},
                {"int32", Type::Int32},    {"uint", Type::Uint32},     {"uint32", Type::Uint32},
                {"float", Type::Float32},  {"float32", Type::Float32}, {"double", Type::Float64},
                {"float64", Type::Float64}};
  for (const auto& k : kTypes)
    if (name == k.name) return t = k.type, true;
  return false;
}

std::size_t size_of(Type t) {
  switch (t) {
    case Type::Int8:
    case Type::Uint8:
      return 1;
    case Type::Int16:
    case Type::Uint16:
      return 2;
    case Type::Int32:
    case Type::Uint32:
    case Type::Float32:
      return 4;
    case Type::Float64:
      return 8;
  }
  return 1;
}

bool is_float(Type t) {
  return t == Type::Float32 || t == Type::Float64;
}

struct Property {
  std::string name;
  Type type = Type::Float32;
  bool list = false;
  Type count_type = Type::Uint8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  std::size_t line = 0;  // the header's `element` line
};

// The body: values one at a time, as text tokens or binary numbers of either byte order.
class Body {
 public:
  Body(const std::string& data, std::size_t pos, std::size_t line, Format format,
       const std::string& name)
      : data_(data), pos_(pos), line_(line), format_(format), name_(name) {}

  std::size_t left() const { return data_.size() - pos_; }

  // The next value as a double (exact for every integer type). False at the end of the file.
  bool value(Type t, double& out) {
    if (format_ == Format::Ascii) return token(t, out);
    const std::size_t n = size_of(t);
    if (left() < n) return false;
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (format_ == Format::Big)
      for (std::size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    switch (t) {
      case Type::Int8:
        out = double(std::int8_t(b[0]));
        break;
      case Type::Uint8:
        out = double(b[0]);
        break;
      case Type::Int16:
        out = double(load<std::int16_t>(b));
        break;
      case Type::Uint16:
        out = double(load<std::uint16_t>(b));
        break;
      case Type::Int32:
        out = double(load<std::int32_t>(b));
        break;
      case Type::Uint32:
        out = double(load<std::uint32_t>(b));
        break;
      case Type::Float32:
        out = double(load<float>(b));
        break;
      case Type::Float64:
        out = load<double>(b);
        break;
    }
    return true;
  }

  // "name:LINE: what" in an ASCII body, "name: what" in a binary one.
  [[noreturn]] void fail(const std::string& what) const {
    if (format_ == Format::Ascii) throw InputError(fmt::format("{}:{}: {}", name_, line_, what));
    throw InputError(fmt::format("{}: {}", name_, what));
  }

 private:
  template <class T>
  static T load(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return v;
  }

  // White space between an ASCII body's words (a test a character: strchr on the set would
  // search it for each).
  static bool space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

  bool token(Type t, double& out) {
    while (pos_ < data_.size() && space(data_[pos_])) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= data_.size()) return false;
    std::size_t end = pos_;
    while (end < data_.size() && !space(data_[end]) && data_[end] != '\0') ++end;
    const char* first = data_.data() + pos_;
    const char* last = data_.data() + end;
    pos_ = end;
    if (*first == '+') ++first;  // from_chars takes no leading '+'
    std::from_chars_result r{};
    if (is_float(t)) {
      r = std::from_chars(first, last, out);
    } else {
      std::int64_t i = 0;
      r = std::from_chars(first, last, i);
      out = double(i);
    }
    if (r.ec != std::errc() || r.ptr != last)
      fail(fmt::format(
          "'{}' is not {}", std::string_view(first, std::size_t(last - first)),
          is_float(t) ? "a number" : "an integer (the header gives it an integer type)"));
    return true;
  }

  const std::string& data_;
  std::size_t pos_;
  std::size_t line_;
  Format format_;
  const std::string& name_;
};

// The header: the format, the elements with their properties, and where the body starts.
struct Header {
  Format format = Format::Ascii;
  std::vector<Element> elements;
  std::size_t body = 0, lines = 0;  // the body's first byte; the header's lines
  std::vector<std::string> warnings;  // header lines skipped, a line each
};

std::vector<std::string_view> words(std::string_view l) {
  std::vector<std::string_view> w;
  std::size_t i = 0;
  while (i < l.size()) {
    while (i < l.size() && (l[i] == ' ' || l[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < l.size() && l[j] != ' ' && l[j] != '\t') ++j;
    if (j > i) w.push_back(l.substr(i, j - i));
    i = j;
  }
  return w;
}

// A `property` line's words (after "property").
Property read_property(const std::vector<std::string_view>& w,
                       const std::function<void(const std::string&)>& fail) {
  Property p;
  if (w.size() == 5 && w[1] == "list") {
    p.list = true;
    if (!type_of(w[2], p.count_type) || is_float(p.count_type))
      fail(fmt::format("'{}' is not a list count type", w[2]));
    if (!type_of(w[3], p.type)) fail(fmt::format("unknown type '{}'", w[3]));
    p.name = std::string(w[4]);
  } else if (w.size() == 3) {
    if (!type_of(w[1], p.type)) fail(fmt::format("unknown type '{}'", w[1]));
    p.name = std::string(w[2]);
  } else {
    fail("expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
  }
  return p;
}

Header read_header(const std::string& data, const std::string& name) {
  std::size_t pos = 0, line_no = 0;
  std::string_view line;
  const auto next_line = [&]() {
    if (pos >= data.size()) return false;
    const std::size_t end = std::min(data.find('\n', pos), data.size());
    line = std::string_view(data.data() + pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = std::min(end + 1, data.size());  // a last line without '\n' ends the data
    ++line_no;
    return true;
  };
  const std::function<void(const std::string&)> fail = [&](const std::string& what) {
    throw InputError(fmt::format("{}:{}: {}", name, line_no, what));
  };
  if (!next_line() || line != "ply") fail("not a PLY file (it must start with 'ply')");
  Header h;
  CappedWarnings warnings(h.warnings);
  bool have_format = false;
  for (;;) {
    if (!next_line()) fail("the header has no 'end_header'");
    const std::vector<std::string_view> w = words(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      if (w.size() != 1) fail("expected 'end_header' alone on its line");
      break;
    }
    if (w[0] == "format") {
      if (w.size() != 3 || w[2] != "1.0")
        fail("expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
      if (w[1] == "ascii")
        h.format = Format::Ascii;
      else if (w[1] == "binary_little_endian")
        h.format = Format::Little;
      else if (w[1] == "binary_big_endian")
        h.format = Format::Big;
      else
        fail(fmt::format("unknown format '{}'", w[1]));
      have_format = true;
    } else if (w[0] == "element") {
      Element e;
      if (w.size() != 3) fail("expected 'element NAME COUNT'");
      e.name = std::string(w[1]);
      e.line = line_no;
      const auto r = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (r.ec != std::errc() || r.ptr != w[2].data() + w[2].size())
        fail(fmt::format("element {}: '{}' is not a count", w[1], w[2]));
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty()) fail("a property before any element");
      h.elements.back().properties.push_back(read_property(w, fail));
    } else {
      // Not PLY, but a note some exporters (Blender 2.4's) write without 'comment': skipped,
      // as a comment, with a warning.
      warnings.add("header lines skipped", [&] {
        const std::string_view shown = utf8_prefix(line, 24);
        return fmt::format("{}:{}: '{}{}' is not a PLY header line: skipped", name, line_no,
                           shown, shown.size() < line.size() ? "…" : "");
      });
    }
  }
  warnings.close(name);
  if (!have_format) fail("the header has no 'format' line");
  h.body = pos, h.lines = line_no;
  return h;
}

// Which element and property is what: checked against the header, and each element's count
// against the least bytes its instances can take of the body.
struct Layout {
  const Element* vertex = nullptr;
  const Element* face = nullptr;
  int xyz[3] = {-1, -1, -1}, nxyz[3] = {-1, -1, -1};
  bool has_normals = false;
  int indices = -1;  // the face's index list
};

Layout layout_of(const Header& h, const std::string& data, const std::string& name) {
  Layout l;
  const std::size_t body = data.size() - h.body;
  std::uint64_t least = 0;
  for (const Element& e : h.elements) {
    // Instances of nothing take no bytes, so no size of file bounds their count: refused, as
    // no exporter writes them.
    if (e.properties.empty() && e.count > 0)
      throw InputError(fmt::format("{}:{}: element {} declares {} instances but no properties",
                                   name, e.line, e.name, e.count));
    if (e.name == "vertex" && !l.vertex) l.vertex = &e;
    if (e.name == "face" && !l.face) l.face = &e;
    std::uint64_t bytes = 0;
    for (const Property& p : e.properties)
      bytes += h.format == Format::Ascii ? 2 : size_of(p.list ? p.count_type : p.type);
    if (bytes > 0 && e.count > body / bytes)
      throw InputError(fmt::format(
          "{}: the header declares {} {} elements, more than the file's {} bytes can hold", name,
          e.count, e.name, data.size()));
    least += e.count * bytes;
  }
  if (least > body)
    throw InputError(
        fmt::format("{}: the header declares more elements than the file's {} "
                    "bytes can hold",
                    name, data.size()));
  if (!l.vertex) throw InputError(fmt::format("{}: no 'vertex' element", name));
  for (std::size_t i = 0; i < l.vertex->properties.size(); ++i) {
    const Property& p = l.vertex->properties[i];
    static const char* const kAxes[3][2] = {{"x", "nx"}, {"y", "ny"}, {"z", "nz"}};
    for (int k = 0; k < 3; ++k) {
      if (!p.list && p.name == kAxes[k][0]) l.xyz[k] = int(i);
      if (!p.list && p.name == kAxes[k][1]) l.nxyz[k] = int(i);
    }
  }
  if (l.xyz[0] < 0 || l.xyz[1] < 0 || l.xyz[2] < 0)
    throw InputError(fmt::format("{}: the vertex element needs properties x, y and z", name));
  l.has_normals = l.nxyz[0] >= 0 && l.nxyz[1] >= 0 && l.nxyz[2] >= 0;
  if (l.face)
    for (std::size_t i = 0; i < l.face->properties.size(); ++i) {
      const Property& p = l.face->properties[i];
      if (p.list && (p.name == "vertex_indices" || p.name == "vertex_index")) l.indices = int(i);
    }
  if (l.face && l.indices < 0)
    throw InputError(fmt::format("{}: the face element has no list 'vertex_indices'", name));
  if (l.face && is_float(l.face->properties[std::size_t(l.indices)].type))
    throw InputError(fmt::format("{}: face indices must be integers", name));
  return l;
}

// Instance i of element e: its scalar properties into `values`, and (the face list) its
// corners, each checked against the vertex count.
void read_instance(Body& in, Format format, const Element& e, std::uint64_t i, const Layout& l,
                   std::vector<double>& values, std::vector<std::uint32_t>& corners) {
  const Element* vertex = l.vertex;
  const bool is_face = &e == l.face;
  const char* what = &e == vertex ? "vertex" : is_face ? "face" : e.name.c_str();
  for (std::size_t k = 0; k < e.properties.size(); ++k) {
    const Property& p = e.properties[k];
    if (!p.list) {
      if (!in.value(p.type, values[k]))
        in.fail(fmt::format("file ends after {} of {} {} elements", i, e.count, e.name));
      continue;
    }
    double count = 0;
    if (!in.value(p.count_type, count))
      in.fail(fmt::format("file ends after {} of {} {} elements", i, e.count, e.name));
    const bool face_list = is_face && int(k) == l.indices;
    if (count < 0 || (face_list && (count < 3 || count > double(kMaxFaceCorners))))
      in.fail(fmt::format("{} {}: {} vertices (a face needs 3 to {})", what, i, count,
                          kMaxFaceCorners));
    const std::uint64_t n = std::uint64_t(count);
    if (format != Format::Ascii && n > in.left() / size_of(p.type))
      in.fail(fmt::format("{} {}: a list of {} values, more than the file has left", what, i, n));
    if (face_list) corners.resize(n);
    for (std::uint64_t j = 0; j < n; ++j) {
      double v = 0;
      if (!in.value(p.type, v))
        in.fail(fmt::format("file ends after {} of {} {} elements", i, e.count, e.name));
      if (!face_list) continue;
      if (v < 0 || v >= double(vertex->count))
        in.fail(fmt::format("face {}: index {} out of range (the mesh has {} vertices)", i,
                            std::int64_t(v), vertex->count));
      corners[j] = std::uint32_t(v);
    }
  }
}

}  // namespace

Mesh read_ply(const std::string& data, const std::string& name) {
  const Header h = read_header(data, name);
  const Layout l = layout_of(h, data, name);
  Mesh mesh;
  mesh.warnings = h.warnings;
  mesh.positions.reserve(l.vertex->count);
  if (l.has_normals) mesh.normals.reserve(l.vertex->count);
  if (l.face) mesh.triangles.reserve(l.face->count), mesh.polygons.reserve(l.face->count);
  Body in(data, h.body, h.lines + 1, h.format, name);
  std::vector<double> values;
  std::vector<std::uint32_t> corners;
  const auto value = [&](int property) { return float(values[std::size_t(property)]); };
  for (const Element& e : h.elements) {
    values.resize(e.properties.size());
    for (std::uint64_t i = 0; i < e.count; ++i) {
      read_instance(in, h.format, e, i, l, values, corners);
      if (&e == l.vertex) {
        const glm::vec3 p{value(l.xyz[0]), value(l.xyz[1]), value(l.xyz[2])};
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
          in.fail(fmt::format("vertex {}: coordinate is not finite", i));
        mesh.positions.push_back(p);
        if (l.has_normals)
          mesh.normals.emplace_back(value(l.nxyz[0]), value(l.nxyz[1]), value(l.nxyz[2]));
      } else if (&e == l.face) {
        mesh.add_polygon(corners.data(), corners.size());
      }
    }
  }
  return mesh;
}

}  // namespace shadelab::detail
