// The OBJ reader: Wavefront's text format, read in this process (Assimp's reader ran in the
// importer process; this one is ten times faster and names the line of every defect). The
// material libraries its mtllib lines name are read by mtl.cpp.
//
// OBJ: `v x y z [w | r g b]`, `vt u [v [w]]`, `vn x y z`, `f`/`fo` with corners `v`, `v/t`,
// `v//n` or `v/t/n` (1-based; a negative index counts back from the last one read), `usemtl`,
// `mtllib`; a line ending in '\' continues on the next; '#' starts a comment. Lines and points
// (`l`, `p`), groups and smoothing (`g`, `o`, `s`, …) are skipped; free-form geometry and any
// other statement are skipped with a warning. A file of more than 1 MiB is cut into
// one piece a thread at line ends and the pieces parsed in parallel; their counts then place
// each piece's relative indices and line numbers.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <set>
#include <string_view>
#include <vector>

#include <sys/stat.h>

#include <cerrno>

#include <fmt/format.h>

#include "base/input.h"
#include "base/warnings.h"
#include "mesh/obj_text.h"
#include "mesh/text_pieces.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"

namespace shadelab::detail {

namespace {

// An MTL file larger than this is not a material library.
constexpr std::uint64_t kMaxMtlBytes = std::uint64_t(64) << 20;
// No face's corner is absent of a position; 0 marks an absent texture or normal index (OBJ's
// indices are never 0).
constexpr std::int64_t kAbsent = 0;
constexpr std::uint32_t kMiss32 = ~0u;  // no such index

bool parse_index(const char*& p, const char* end, std::int64_t& out) {
  const char* first = p;
  if (first < end && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, end, out);
  if (ec != std::errc() || out == 0) return false;
  p = ptr;
  return true;
}

struct Corner {
  std::int64_t v = 0, t = kAbsent, n = kAbsent;  // as the file gives them
};

struct Face {
  std::uint32_t first = 0, count = 0;  // its corners
  std::uint32_t line = 0;              // in its piece
  std::uint32_t material = 0;          // into the piece's usemtl names; 0: none
  std::uint64_t v_seen = 0, t_seen = 0, n_seen = 0;  // read before it, in its piece
};

// What one piece of the file holds, its counts and numbers its own.
struct Piece {
  std::vector<glm::vec3> v, vn;
  std::vector<glm::vec2> vt;
  std::vector<Corner> corners;
  std::vector<Face> faces;
  // The materials its faces name, in order; 0: the one in use where the piece begins (none in
  // the first piece; the last usemtl of those before it in the others).
  std::vector<std::string> usemtl{""};
  std::vector<std::uint32_t> usemtl_line{0};
  struct Library {
    std::uint32_t line;
    std::string file;
  };
  std::vector<Library> mtllib;
  struct Note {
    std::uint32_t line;
    std::string word;  // the statement skipped
  };
  std::vector<Note> skipped;
  std::size_t lines = 0;
  std::uint32_t error_line = 0;  // 0: none
  std::string error;
};

bool is_ignored(std::string_view w) {
  static const std::set<std::string_view> kIgnored = {
      "l", "p", "g", "o", "s", "mg", "bevel", "c_interp", "d_interp", "lod", "shadow_obj",
      "trace_obj", "maplib", "usemap", "vp"};
  return kIgnored.count(w) > 0;
}

bool is_free_form(std::string_view w) {
  static const std::set<std::string_view> kFreeForm = {
      "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim",
      "hole", "scrv", "sp", "end", "con"};
  return kFreeForm.count(w) > 0;
}

// A face's corners into the piece; false (and the error) for a malformed one.
bool parse_face(Words& words, Piece& piece, std::string& error) {
  Face face;
  face.first = std::uint32_t(piece.corners.size());
  face.v_seen = piece.v.size(), face.t_seen = piece.vt.size(), face.n_seen = piece.vn.size();
  face.material = std::uint32_t(piece.usemtl.size() - 1);
  for (std::string_view w = words.next(); !w.empty(); w = words.next()) {
    Corner c;
    const char* p = w.data();
    const char* end = w.data() + w.size();
    bool ok = parse_index(p, end, c.v);
    if (ok && p < end) {  // "/t", "/t/n" or "//n"
      ok = *p++ == '/';
      if (ok && p < end && *p != '/') ok = parse_index(p, end, c.t);
      if (ok && p < end) ok = *p++ == '/' && parse_index(p, end, c.n);
      ok = ok && p == end;
    }
    if (!ok) {
      error = fmt::format("f: '{}' is not a corner (v, v/t, v//n or v/t/n, each a nonzero index)",
                          w);
      return false;
    }
    if (piece.corners.size() - face.first == kMaxFaceCorners) {
      error = fmt::format("f: more than {} corners", kMaxFaceCorners);
      return false;
    }
    piece.corners.push_back(c);
  }
  face.count = std::uint32_t(piece.corners.size() - face.first);
  if (face.count < 3) {
    error = fmt::format("f: {} corner{} (a face needs 3 to {})", face.count,
                        face.count == 1 ? "" : "s", kMaxFaceCorners);
    return false;
  }
  piece.faces.push_back(face);
  return true;
}

// One statement of a piece; false (and the error) for a malformed one.
bool parse_statement(std::uint32_t line_no, std::string_view line, Piece& piece,
                     std::string& error) {
  Words words(line);
  const std::string_view key = words.next();
  if (key.empty()) return true;
  float x[7];
  std::string bad;  // a number out of range or not finite
  const auto refuse = [&](const char* expected) {
    error = bad.empty() ? std::string(expected) : fmt::format("{}: {}", key, bad);
    return false;
  };
  if (key == "v") {
    const int n = parse_floats(words, x, 7, &bad);
    if (n < 3) return refuse("v: expected x y z (and w, or r g b)");
    piece.v.emplace_back(x[0], x[1], x[2]);
  } else if (key == "vn") {
    if (parse_floats(words, x, 3, &bad) != 3) return refuse("vn: expected x y z");
    piece.vn.emplace_back(x[0], x[1], x[2]);
  } else if (key == "vt") {
    const int n = parse_floats(words, x, 3, &bad);
    if (n < 1) return refuse("vt: expected u (v (w))");
    piece.vt.emplace_back(x[0], n > 1 ? x[1] : 0.f);
  } else if (key == "f" || key == "fo") {
    if (!parse_face(words, piece, error)) return false;
    piece.faces.back().line = line_no;
  } else if (key == "usemtl") {
    // A name left empty (as some exporters write it) is the default material.
    piece.usemtl.emplace_back(words.rest());
    piece.usemtl_line.push_back(line_no);
  } else if (key == "mtllib") {
    // Several libraries may follow; a single one may hold spaces (Blender writes it so).
    const std::string_view rest = words.rest();
    if (rest.empty()) return error = "mtllib: expected a file", false;
    piece.mtllib.push_back({line_no, std::string(rest)});
  } else if (!is_ignored(key)) {
    piece.skipped.push_back({line_no, std::string(key)});
  }
  return true;
}

void parse_piece(const std::string& text, std::size_t begin, std::size_t end, Piece& piece) {
  piece.lines = for_each_line(text, begin, end, [&](std::size_t line_no, std::string_view line) {
    if (piece.error_line != 0) return;
    // Line numbers of a piece fit: a piece is at most the 4 GiB a mesh file may have.
    if (!parse_statement(std::uint32_t(line_no), line, piece, piece.error))
      piece.error_line = std::uint32_t(line_no);
  });
}

}  // namespace

namespace {

// The files an `mtllib` line names: the whole rest of the line when a file beside the OBJ has
// that name (one name with spaces, as Blender writes it), else each word.
std::vector<std::string> library_files(const std::string& rest, const std::filesystem::path& dir) {
  std::string whole = rest;
  std::replace(whole.begin(), whole.end(), '\\', '/');  // written on Windows
  struct stat st {};
  if (whole.find_first_of(" \t") == std::string::npos || ::lstat((dir / whole).c_str(), &st) == 0)
    return {whole};
  std::vector<std::string> files;
  Words words(whole);
  for (std::string_view w = words.next(); !w.empty(); w = words.next()) files.emplace_back(w);
  return files;
}

// Why a material library cannot be read ("is missing", "is a directory", …), or "" when it is a
// regular file.
std::string unreadable_library(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return errno == ENOENT ? "is missing" : fmt::format("cannot be read ({})", std::strerror(errno));
  if (S_ISDIR(st.st_mode)) return "is a directory";
  if (!S_ISREG(st.st_mode)) return "is not a regular file (a device, FIFO or socket)";
  return "";
}

// The material libraries a file names, read once each, their materials in the order they are
// defined (a name defined twice keeps its first); a library that is missing or not a regular
// file is a warning.
ObjMaterials read_libraries(const std::vector<Piece>& pieces,
                            const std::vector<std::size_t>& first_line,
                            const std::string& name, const std::filesystem::path& dir,
                            std::vector<std::string>& warnings) {
  ObjMaterials all;
  std::set<std::string> read, defined;
  for (std::size_t k = 0; k < pieces.size(); ++k)
    for (const Piece::Library& lib : pieces[k].mtllib)
      for (const std::string& file : library_files(lib.file, dir)) {
        if (!read.insert(file).second) continue;
        const std::filesystem::path path = dir / file;
        const std::size_t line = first_line[k] + lib.line;
        if (const std::string why = unreadable_library(path); !why.empty()) {
          warnings.push_back(fmt::format("{}:{}: its material library {} {}: the model renders "
                                         "with the default material",
                                         name, line, file, why));
          continue;
        }
        const ObjMaterials lib_materials = read_mtl(
            read_regular_file(path, path.string(), kMaxMtlBytes, "a material library"),
            path.string(), path.parent_path());
        warnings.insert(warnings.end(), lib_materials.warnings.begin(),
                        lib_materials.warnings.end());
        for (std::size_t m = 0; m < lib_materials.materials.size(); ++m) {
          if (!defined.insert(lib_materials.names[m]).second) continue;
          all.materials.push_back(lib_materials.materials[m]);
          all.names.push_back(lib_materials.names[m]);
          all.textures.push_back(lib_materials.textures[m]);
        }
      }
  return all;
}

// Resolves a corner's index of one kind: 1-based, or negative counting back from `seen` (those
// read before its face); −1 when it lies outside [0, total).
std::int64_t resolve(std::int64_t index, std::uint64_t seen, std::uint64_t total) {
  const std::int64_t i = index > 0 ? index - 1 : std::int64_t(seen) + index;
  return i >= 0 && std::uint64_t(i) < total ? i : -1;
}

}  // namespace

namespace {

// The pieces of a parse, each one's place in the whole file: its first line, and the faces and
// vertices of each kind before it.
struct Layout {
  std::vector<std::size_t> first_line, first_face;
  std::vector<std::uint64_t> v0, t0, n0;
  std::uint64_t nv = 0, nt = 0, nn = 0, corners = 0;  // the file's
};

std::vector<Piece> parse_pieces(const std::string& text) {
  const std::vector<std::size_t> starts = piece_starts(text);
  std::vector<Piece> pieces(starts.size() - 1);
  parallel_pieces(pieces.size(), [&](std::size_t k) {
    parse_piece(text, starts[k], starts[k + 1], pieces[k]);
  });
  return pieces;
}

// The pieces' layout; throws the first error of the file (in its order) with its line.
Layout lay_out(const std::vector<Piece>& pieces, const std::string& name) {
  const std::size_t n = pieces.size();
  Layout l;
  l.first_line.assign(n, 0), l.first_face.assign(n, 0);
  l.v0.assign(n, 0), l.t0.assign(n, 0), l.n0.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const Piece& p = pieces[k];
    if (k > 0) {
      const Piece& q = pieces[k - 1];
      l.first_line[k] = l.first_line[k - 1] + q.lines;
      l.first_face[k] = l.first_face[k - 1] + q.faces.size();
      l.v0[k] = l.v0[k - 1] + q.v.size(), l.t0[k] = l.t0[k - 1] + q.vt.size();
      l.n0[k] = l.n0[k - 1] + q.vn.size();
    }
    if (p.error_line)
      throw InputError(fmt::format("{}:{}: {}", name, l.first_line[k] + p.error_line, p.error));
    l.corners += p.corners.size();
  }
  l.nv = l.v0[n - 1] + pieces[n - 1].v.size();
  l.nt = l.t0[n - 1] + pieces[n - 1].vt.size();
  l.nn = l.n0[n - 1] + pieces[n - 1].vn.size();
  if (l.nv >= std::uint64_t(kMiss32))
    throw InputError(fmt::format("{}: {} vertices, more than a mesh may have", name, l.nv));
  return l;
}

// Every corner's indices, resolved and checked: position, texture coordinate and normal, the
// last two kMiss32 where the corner has none — and empty where the file has no texture
// coordinates (no normals): a scan's corners would carry two arrays of kMiss32.
struct Corners {
  std::vector<std::uint32_t> v, t, n;
  bool all_normals = false;  // every corner has one
};

Corners resolve_corners(const std::vector<Piece>& pieces, const Layout& l,
                        const std::string& name) {
  Corners out;
  out.v.reserve(l.corners);
  if (l.nt > 0) out.t.reserve(l.corners);
  if (l.nn > 0) out.n.reserve(l.corners);
  out.all_normals = l.nn > 0;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const Piece& p = pieces[k];
    for (std::size_t f = 0; f < p.faces.size(); ++f) {
      const Face& face = p.faces[f];
      const auto fail = [&](const char* kind, std::int64_t index, std::uint64_t total) {
        throw InputError(fmt::format(
            "{}:{}: face {}: {}index {} out of range (the mesh has {} {})", name,
            l.first_line[k] + face.line, l.first_face[k] + f, kind, index, total,
            *kind == 't' ? "texture coordinates" : *kind == 'n' ? "normals" : "vertices"));
      };
      // One kind of index: absent (where allowed), or resolved into [0, total).
      const auto index = [&](std::int64_t i, std::uint64_t seen, std::uint64_t total,
                             const char* kind) {
        if (i == kAbsent) return kMiss32;
        const std::int64_t r = resolve(i, seen, total);
        if (r < 0) fail(kind, i, total);
        return std::uint32_t(r);
      };
      for (std::uint32_t j = 0; j < face.count; ++j) {
        const Corner& c = p.corners[face.first + j];
        out.v.push_back(index(c.v, l.v0[k] + face.v_seen, l.nv, ""));
        const std::uint32_t t = index(c.t, l.t0[k] + face.t_seen, l.nt, "texture ");
        const std::uint32_t n = index(c.n, l.n0[k] + face.n_seen, l.nn, "normal ");
        if (l.nt > 0) out.t.push_back(t);
        if (l.nn > 0) out.n.push_back(n);
        out.all_normals = out.all_normals && c.n != kAbsent;
      }
    }
  }
  return out;
}

// The mesh's vertices: one a distinct (position, texture coordinate, normal) a corner uses, of
// the kinds the mesh keeps — the file's positions as they are when it keeps neither. Returns
// each corner's vertex.
std::vector<std::uint32_t> make_vertices(const std::vector<Piece>& pieces, const Layout& l,
                                         const Corners& c, bool keep_uv, Mesh& mesh) {
  std::vector<glm::vec3> v_all;
  v_all.reserve(l.nv);
  for (const Piece& p : pieces) v_all.insert(v_all.end(), p.v.begin(), p.v.end());
  const bool keep_n = c.all_normals;
  if (!keep_uv && !keep_n) {
    mesh.positions = std::move(v_all);
    return c.v;
  }
  std::vector<glm::vec2> t_all;
  std::vector<glm::vec3> n_all;
  for (const Piece& p : pieces) {
    t_all.insert(t_all.end(), p.vt.begin(), p.vt.end());
    n_all.insert(n_all.end(), p.vn.begin(), p.vn.end());
  }
  // Per position, a chain of the vertices made of it (`next`), with their other indices.
  std::vector<std::uint32_t> vertex_of(c.v.size()), head(l.nv, kMiss32), next, made_t, made_n;
  for (std::size_t i = 0; i < c.v.size(); ++i) {
    const std::uint32_t t = keep_uv && !c.t.empty() ? c.t[i] : kMiss32;
    const std::uint32_t nr = keep_n ? c.n[i] : kMiss32;
    std::uint32_t at = head[c.v[i]];
    while (at != kMiss32 && (made_t[at] != t || made_n[at] != nr)) at = next[at];
    if (at == kMiss32) {
      at = std::uint32_t(mesh.positions.size());
      mesh.positions.push_back(v_all[c.v[i]]);
      if (keep_uv) mesh.uvs.push_back(t == kMiss32 ? glm::vec2(0.f) : t_all[t]);
      if (keep_n) mesh.normals.push_back(n_all[nr]);
      made_t.push_back(t), made_n.push_back(nr);
      next.push_back(head[c.v[i]]);
      head[c.v[i]] = at;
    }
    vertex_of[i] = at;
  }
  return vertex_of;
}

// Each statement skipped, once a kind, with its first line.
void warn_skipped(const std::vector<Piece>& pieces, const Layout& l, const std::string& name,
                  std::vector<std::string>& warnings) {
  std::set<std::string> noted;
  CappedWarnings capped(warnings);
  for (std::size_t k = 0; k < pieces.size(); ++k)
    for (const Piece::Note& s : pieces[k].skipped)
      if (noted.insert(s.word).second)
        capped.add("statements skipped", [&] {
          return fmt::format(
              "{}:{}: '{}' {}: skipped", name, l.first_line[k] + s.line, s.word,
              is_free_form(s.word) ? "is free-form geometry, which shadelab does not tessellate"
                                   : "is not an OBJ statement shadelab reads");
        });
  capped.close(name);
}

// The faces cut into triangles, with their materials' slots (kMiss32: the default material);
// in a file whose material libraries were read, a usemtl that none defines is a warning. An empty
// name is a material's too (Blender writes `newmtl` and `usemtl` so), or else the default.
// Returns whether any face has a material.
bool add_faces(const std::vector<Piece>& pieces, const Layout& l, const ObjMaterials& lib,
               const std::vector<std::uint32_t>& vertex_of, const std::string& name,
               Mesh& mesh, std::vector<std::uint32_t>& material_of) {
  // Without a library read (none named, or each missing: a warning already), usemtl's names are
  // labels.
  const bool named_libraries = !lib.names.empty();
  std::map<std::string, std::uint32_t> slot_of;
  for (std::size_t m = 0; m < lib.names.size(); ++m)
    slot_of.emplace(lib.names[m], std::uint32_t(m));
  std::set<std::string> unknown;
  CappedWarnings capped(mesh.warnings);
  bool any_material = false;
  std::size_t triangles = 0;  // as add_polygon cuts them: a face of n corners into n − 2
  for (const Piece& p : pieces)
    for (const Face& face : p.faces) triangles += face.count - 2;
  mesh.triangles.reserve(triangles), mesh.polygons.reserve(triangles);
  material_of.reserve(triangles);
  std::size_t c0 = 0;  // the piece's first corner
  std::uint32_t carried = kMiss32;  // the material in use where the piece begins
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const Piece& p = pieces[k];
    std::vector<std::uint32_t> slot(p.usemtl.size(), kMiss32);
    slot[0] = carried;
    for (std::size_t u = 1; u < p.usemtl.size(); ++u) {
      const auto it = slot_of.find(p.usemtl[u]);
      if (it != slot_of.end())
        slot[u] = it->second;
      else if (!p.usemtl[u].empty() && named_libraries && unknown.insert(p.usemtl[u]).second)
        capped.add("materials undefined", [&] {
          return fmt::format(
              "{}:{}: usemtl {}: no material library of the file defines it: its faces have the "
              "default material",
              name, l.first_line[k] + p.usemtl_line[u], p.usemtl[u]);
        });
    }
    carried = slot.back();
    for (const Face& face : p.faces) {
      mesh.add_polygon(vertex_of.data() + c0 + face.first, face.count);
      const std::uint32_t s = slot[face.material];
      any_material = any_material || s != kMiss32;
      material_of.resize(mesh.triangles.size(), s);
    }
    c0 += p.corners.size();
  }
  capped.close(name);
  return any_material;
}

}  // namespace

Mesh read_obj(const std::string& text, const std::string& name, const std::filesystem::path& dir) {
  // OBJ is text in ASCII or UTF-8: a UTF-8 byte-order mark is skipped, UTF-16 refused by name.
  if (text.compare(0, 2, "\xFE\xFF") == 0 || text.compare(0, 2, "\xFF\xFE") == 0)
    throw InputError(fmt::format("{}: a UTF-16 file; an OBJ file is ASCII or UTF-8 text (save it "
                                 "as UTF-8)",
                                 name));
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0)
    return read_obj(text.substr(3), name, dir);
  const std::vector<Piece> pieces = parse_pieces(text);
  const Layout layout = lay_out(pieces, name);
  Mesh mesh;
  warn_skipped(pieces, layout, name, mesh.warnings);
  ObjMaterials lib = read_libraries(pieces, layout.first_line, name, dir, mesh.warnings);
  const bool any_texture = std::any_of(lib.textures.begin(), lib.textures.end(),
                                       [](const std::string& f) { return !f.empty(); });
  const Corners corners = resolve_corners(pieces, layout, name);
  const std::vector<std::uint32_t> vertex_of =
      make_vertices(pieces, layout, corners, any_texture, mesh);
  std::vector<std::uint32_t> material_of;
  const bool any_material = add_faces(pieces, layout, lib, vertex_of, name, mesh, material_of);
  if (!lib.materials.empty()) {
    mesh.materials = std::move(lib.materials);
    mesh.material_names = std::move(lib.names);
    if (any_texture) mesh.texture_files = std::move(lib.textures);
    if (any_material) mesh.material_of = std::move(material_of);
  }
  return mesh;
}

}  // namespace shadelab::detail
