// Triangle meshes: what a mesh file or a generated shape gives the scene, in object space.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/material.h"
#include "shadelab/texture.h"

namespace shadelab {

// How a mesh's vertex normals are made (normals.h).
// Auto (a scene's default): File where the mesh file gives every vertex a normal, else Average;
// resolved when the scene is read, so that prepare() never sees it.
enum class NormalSource { Average, Area, Angle, File, Exact, Auto };

struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::uvec3> triangles;  // counter-clockwise seen from the front
  // Per triangle: the polygon of the source it was cut from. The notes' vertex normal averages
  // the normals of the *polygons* sharing a vertex; a quad split in two counts once.
  std::vector<std::uint32_t> polygons;
  // Optional normals carried by the source: the file's (normals = "file") or a shape's exact
  // surface normals (normals = "exact"); per triangle corner, indices into `normals` — empty
  // when they are the triangles' own indices (a generated grid's: one normal a vertex).
  std::vector<glm::vec3> normals;
  std::vector<glm::uvec3> normal_corners;
  // Optional texture coordinates, indexed like the normals: per corner into `uvs`, or (empty
  // uv_corners) by the triangles' own indices.
  std::vector<glm::vec2> uvs;
  std::vector<glm::uvec3> uv_corners;
  // Optional materials of the file's own (MTL, glTF), with one index per triangle.
  std::vector<Material> materials;
  std::vector<std::uint32_t> material_of;
  // Per material (empty: none has one), its base-colour texture: as the importer found it, the
  // file (a path) or "*N" for the file's embedded image N (`embedded`: its encoded bytes); once
  // loaded (load_mesh), decoded into `textures` (null: the material has none).
  std::vector<std::string> texture_files;
  static constexpr const char* kEmptyTexture = "*empty";  // a texture whose image has no bytes
  std::vector<std::string> material_names;  // per material (empty: unnamed), for messages
  std::vector<std::string> embedded;
  std::vector<std::shared_ptr<const Texture>> textures;
  std::size_t degenerate = 0;  // zero-area triangles dropped by remove_degenerate()
  std::size_t concave_fanned = 0;  // concave polygons of more than 1024 corners, fanned (a warning)
  std::vector<std::string> warnings;  // what load_mesh read but could not use, a line each

  std::size_t triangle_count() const { return triangles.size(); }
  // Triangle t's three indices into `normals`.
  glm::uvec3 normal_corner(std::size_t t) const {
    return normal_corners.empty() ? triangles[t] : normal_corners[t];
  }
  glm::uvec3 uv_corner(std::size_t t) const {
    return uv_corners.empty() ? triangles[t] : uv_corners[t];
  }
  // Room for this many positions (and normals, when `with_normals`) and triangles: a generator
  // that knows its counts fills its arrays without regrowing them.
  void reserve(std::size_t vertices, std::size_t triangle_count, bool with_normals);
  // Appends a polygon as triangles of one polygon id, in its winding: a convex one as the fan
  // v0 v1 v2, v0 v2 v3, …; a concave one (its corners among `positions`, at most 1024 of them)
  // by ear clipping in the plane it faces, so that the triangles cover the polygon and no more;
  // a concave one of more corners as the fan, counted in concave_fanned.
  void add_polygon(const std::uint32_t* indices, std::size_t count);
};

// Loads a mesh file (a regular file of at most 4 GiB): OFF, PLY and OBJ/MTL with shadelab's own
// readers (exact errors, sizes checked before allocating), STL, glTF and the rest through Assimp
// in the importer process (import_isolated). Identical positions are welded so that faces share
// vertices; zero-area triangles are dropped and counted. Throws InputError naming the file (and
// line or face) on any defect, and on an importer that crashed, hung or ran out of memory.
// The materials' textures are decoded against `textures` (texture.h: the scene's budget); with
// none (a morph target's, or an object's whose scene gives its material: never shown) they are
// not decoded at all.
Mesh load_mesh(const std::filesystem::path& path, TextureBudget* textures);
// The same with a budget of its own.
Mesh load_mesh(const std::filesystem::path& path);

// About how many triangles a mesh file holds, without loading it: the face count of a PLY or OFF
// header (a polygon counted as one) or of a binary STL; else the size over 32 bytes (an OBJ's
// vertex and face lines, a glTF's buffers, near enough). At least 1; 1 for a file that cannot
// be read. For sharing the objects of a scene between processes by their work (render
// --distribute objects); the file's defects are found when it is loaded.
std::uint64_t estimate_mesh_triangles(const std::filesystem::path& path);

// What the importer process may use for a file of `file_bytes`: 256 MiB + 64 bytes a byte of
// the file (at most 90 % of the available memory), and 10 s (SHADELAB_IMPORT_TIMEOUT) + 1 s per
// 4 MiB, of wall-clock and of CPU time.
struct ImportLimits {
  std::uint64_t memory_bytes = 0;
  double seconds = 0;
};
ImportLimits import_limits(std::uint64_t file_bytes);

// Runs shadelab-import on `path` under `limits` and returns its mesh, unwelded. Throws
// InputError for the file's faults and the importer's crash, timeout or memory; RunError when
// the importer cannot be started.
Mesh import_isolated(const std::filesystem::path& path, const std::string& name,
                     const ImportLimits& limits);

// Merges vertices with identical positions, keeping the normals' own indexing.
void weld_positions(Mesh& mesh);
// Drops triangles with a repeated index or zero area; adds them to mesh.degenerate.
void remove_degenerate(Mesh& mesh);
// Throws InputError("<name>: …") for non-finite coordinates, indices out of range, no triangles.
void check_mesh(const Mesh& mesh, const std::string& name);

// True when the triangle's corners are collinear (computed exactly enough in double).
bool is_degenerate(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c);

namespace detail {
Mesh read_off(const std::string& text, const std::string& name);
Mesh read_ply(const std::string& data, const std::string& name);
// An OBJ file's mesh; its material libraries are read from `dir` (src/mesh/obj.cpp).
Mesh read_obj(const std::string& text, const std::string& name, const std::filesystem::path& dir);
// A material library's materials, in the order they are defined; map_Kd files relative to `dir`.
struct ObjMaterials {
  std::vector<Material> materials;
  std::vector<std::string> names, textures;  // per material ("": no texture)
  std::vector<std::string> warnings;
};
ObjMaterials read_mtl(const std::string& text, const std::string& name,
                      const std::filesystem::path& dir);
}  // namespace detail

}  // namespace shadelab
