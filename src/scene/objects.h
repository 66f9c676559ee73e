// A scene file's [[objects]]: each object's mesh file or shape (curves and the terrain among
// them), transform, material, normals and morph, read and checked; the shapes' meshes are
// generated only once the whole scene is read, within one triangle budget.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "scene/toml_reader.h"
#include "shadelab/scene.h"

namespace shadelab {

// A shape may not ask for more triangles than this (≈ 5 GB of prepared geometry).
constexpr double kMaxShapeTriangles = 64.0 * 1024 * 1024;

// The triangles the scene's generated shapes may have together, and how many they have so far.
struct ShapeBudget {
  double used = 0, limit = 0;
  TextureBudget textures = {};  // the bytes the scene's textures keep
  // Charges `triangles` to the budget, or fails at `key` before anything is generated.
  void charge(TableReader& r, std::string_view key, double triangles) {
    if (triangles > kMaxShapeTriangles)
      r.fail_value(key,
                   fmt::format("asks for {:.3g} triangles, more than the {:.3g} a shape may have",
                               triangles, kMaxShapeTriangles));
    if (used + triangles > limit)
      r.fail_value(key, fmt::format("brings the scene's shapes to {:.3g} triangles, more than "
                                    "the {:.3g} a scene may generate",
                                    used + triangles, limit));
    used += triangles;
  }
};

// What an object morphs to (`morph_to`): its mesh's generator, run once the whole scene is
// read, and where the key is, for the check that the two meshes match.
struct MorphSource {
  std::function<Mesh()> generate;
  std::string where;  // "file:line:column: objects[i].morph_to"
};

// What normals = "auto" means for a mesh: the author's normals where the file gives them (and
// `from_file` — a loaded mesh file whose surface does not change), else the notes' average.
// Where the file's normals are per face (an STL's always, and any whose normals are their
// faces' own) the average too, within a crease of kPerFaceCrease, so that the surface is smooth
// and its hard edges (a box's) stay hard; `why` says so. A mesh file without normals is averaged
// within kNoNormalsCrease: a cube's 90° edges stay sharp, and a scan stays smooth (of the edges
// between two faces, 0 % of the bunny's are sharper than 75°, 0.04 % of the armadillo's, 1.5 %
// of the 20k-triangle dragon's, while 3.6 % of the fandisk CAD part's are: its creases).
constexpr double kPerFaceCrease = 60.0;
constexpr double kNoNormalsCrease = 75.0;
struct AutoNormals {
  NormalSource source = NormalSource::Average;
  double crease_deg = 180.0;
  std::string why;
};
AutoNormals auto_normals(const Mesh& mesh, bool from_file, const std::filesystem::path& file);

// objects[index]. `load`: the object's geometry is loaded or generated (`generate` receives the
// generator of a shape's mesh, `morph` the morph's); else only its settings are read.
Object read_object(TableReader& r, std::size_t index, const Scene& scene,
                   const std::filesystem::path& base, ShapeBudget& generated, bool load,
                   std::function<Mesh()>& generate, MorphSource& morph);

// The morph's target against the object's mesh: the same vertices and triangles, or an error
// at `morph_to` naming the first difference. Returns the target's positions.
std::vector<glm::vec3> check_morph(const Mesh& mesh, Mesh target, const std::string& where);

}  // namespace shadelab
