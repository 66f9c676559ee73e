// The MTL reader: `newmtl`, `Ka`, `Kd`, `Ks` (one grey or three numbers), `Ns` and `map_Kd` (its
// options skipped, the rest of the line the file, relative to the library's directory); the rest
// of the format (transparency, other maps, illumination models) is not shadelab's model and is
// skipped. A material's unset colours are Assimp's defaults, which OBJ models rendered with
// before: Ka 0, Kd 0.6, Ks 0, Ns 0.

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "base/warnings.h"
#include "mesh/obj_text.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"

namespace shadelab::detail {

namespace {

// A statement's defect: "" when there is none.
using Defect = std::string;

// `Ka`, `Kd` or `Ks`: one grey or r g b. A spectral or XYZ colour is skipped with a warning.
Defect read_colour(std::string_view key, Words words, Material& mat, CappedWarnings& warnings,
                   const std::string& name, std::size_t line_no) {
  if (const std::string_view w = Words(words).next(); w == "spectral" || w == "xyz") {
    warnings.add("colours not RGB", [&] {
      return fmt::format("{}:{}: {} {} is not an RGB colour: skipped", name, line_no, key, w);
    });
    return {};
  }
  float c[3];
  std::string bad;
  const int n = parse_floats(words, c, 3, &bad);
  if (!bad.empty()) return fmt::format("{}: {}", key, bad);
  if (n != 1 && n != 3) return fmt::format("{}: expected r g b (or one grey)", key);
  const glm::vec3 rgb = n == 1 ? glm::vec3(c[0]) : glm::vec3(c[0], c[1], c[2]);
  (key == "Ka" ? mat.ka : key == "Kd" ? mat.kd : mat.ks) = rgb;
  return {};
}

Defect read_exponent(Words words, Material& mat) {
  float ns;
  std::string bad;
  if (parse_floats(words, &ns, 1, &bad) != 1)
    return bad.empty() ? std::string("Ns: expected an exponent") : "Ns: " + bad;
  mat.ns = ns;
  return {};
}

// map_Kd [-option values…] file: the options skipped by their arities, as the MTL format gives
// them; the file relative to the library's directory.
Defect read_texture_map(Words words, const std::filesystem::path& dir, std::string& texture) {
  static const std::map<std::string_view, int> kOptionValues = {
      {"-blendu", 1}, {"-blendv", 1},  {"-bm", 1},  {"-boost", 1}, {"-cc", 1},
      {"-clamp", 1},  {"-imfchan", 1}, {"-mm", 2},  {"-o", 3},     {"-s", 3},
      {"-t", 3},      {"-texres", 1},  {"-type", 1}};
  Words rest = words;
  for (;;) {
    Words probe = rest;
    const std::string_view w = probe.next();
    const auto option = kOptionValues.find(w);
    if (option == kOptionValues.end()) break;
    rest = probe;
    // -o, -s and -t take one to three numbers: the values are the numbers that follow.
    for (int k = 0; k < option->second; ++k) {
      Words value = rest;
      const std::string_view v = value.next();
      float f;
      if (v.empty() || (option->second == 3 && k > 0 && !parse_float(v, f))) break;
      rest = value;
    }
  }
  std::string file(rest.rest());
  if (file.empty()) return "map_Kd: expected a file";
  std::replace(file.begin(), file.end(), '\\', '/');  // written on Windows
  if (std::filesystem::path(file).is_relative()) file = (dir / file).lexically_normal().string();
  texture = file;
  return {};
}

}  // namespace

ObjMaterials read_mtl(const std::string& text, const std::string& name,
                      const std::filesystem::path& dir) {
  ObjMaterials out;
  CappedWarnings warnings(out.warnings);
  std::string error;
  std::size_t error_line = 0;
  // A UTF-8 byte-order mark is skipped, as the OBJ reader skips it.
  const std::size_t begin = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  for_each_line(text, begin, text.size(), [&](std::size_t line_no, std::string_view line) {
    if (error_line) return;
    Words words(line);
    const std::string_view key = words.next();
    if (key.empty()) return;
    const auto fail = [&](std::string what) { error = std::move(what), error_line = line_no; };
    if (key == "newmtl") {
      const std::string_view m = words.rest();  // may be empty (Blender writes it so)
      Material mat;
      mat.ka = glm::vec3(0.f), mat.kd = glm::vec3(0.6f), mat.ks = glm::vec3(0.f), mat.ns = 0.f;
      out.materials.push_back(mat);
      out.names.emplace_back(m);
      out.textures.emplace_back();
      return;
    }
    const bool colour = key == "Ka" || key == "Kd" || key == "Ks";
    if (!colour && key != "Ns" && key != "map_Kd") return;  // not shadelab's model
    if (out.materials.empty()) return fail(fmt::format("{} before any newmtl", key));
    Material& mat = out.materials.back();
    const Defect defect = colour        ? read_colour(key, words, mat, warnings, name, line_no)
                          : key == "Ns" ? read_exponent(words, mat)
                                        : read_texture_map(words, dir, out.textures.back());
    if (!defect.empty()) fail(defect);
  });
  if (error_line) throw InputError(fmt::format("{}:{}: {}", name, error_line, error));
  warnings.close(name);
  return out;
}

}  // namespace shadelab::detail
