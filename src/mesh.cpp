#include "shadelab/mesh.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <assimp/Importer.hpp>

#include "shadelab/error.h"

namespace shadelab {

void Mesh::add_polygon(const std::uint32_t* idx, std::size_t count) {
  const std::uint32_t id = polygons.empty() ? 0 : polygons.back() + 1;
  for (std::size_t j = 1; j + 1 < count; ++j) {
    triangles.emplace_back(idx[0], idx[j], idx[j + 1]);
    polygons.push_back(id);
  }
}

bool is_degenerate(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::dvec3 n = glm::cross(glm::dvec3(b) - glm::dvec3(a), glm::dvec3(c) - glm::dvec3(a));
  return n.x == 0.0 && n.y == 0.0 && n.z == 0.0;
}

void weld_positions(Mesh& mesh) {
  struct Key {
    float x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::uint32_t b[3];
      std::memcpy(b, &k, sizeof b);
      return (std::size_t(b[0]) * 73856093u) ^ (std::size_t(b[1]) * 19349663u) ^
             (std::size_t(b[2]) * 83492791u);
    }
  };
  std::unordered_map<Key, std::uint32_t, Hash> seen;
  seen.reserve(mesh.positions.size());
  std::vector<std::uint32_t> remap(mesh.positions.size());
  std::vector<glm::vec3> welded;
  welded.reserve(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec3 p = mesh.positions[i] + glm::vec3(0.f);  // -0 and +0 are one position
    auto [it, inserted] = seen.try_emplace(Key{p.x, p.y, p.z}, std::uint32_t(welded.size()));
    if (inserted) welded.push_back(p);
    remap[i] = it->second;
  }
  if (!mesh.normals.empty() && mesh.normal_corners.empty()) mesh.normal_corners = mesh.triangles;
  for (auto& t : mesh.triangles) t = {remap[t.x], remap[t.y], remap[t.z]};
  mesh.positions = std::move(welded);
}

void remove_degenerate(Mesh& mesh) {
  std::size_t kept = 0;
  const bool has_normals = !mesh.normal_corners.empty();
  const bool has_materials = !mesh.material_of.empty();
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const glm::uvec3 t = mesh.triangles[i];
    const bool bad = t.x == t.y || t.y == t.z || t.x == t.z ||
                     is_degenerate(mesh.positions[t.x], mesh.positions[t.y], mesh.positions[t.z]);
    if (bad) {
      ++mesh.degenerate;
      continue;
    }
    mesh.triangles[kept] = t;
    mesh.polygons[kept] = mesh.polygons[i];
    if (has_normals) mesh.normal_corners[kept] = mesh.normal_corners[i];
    if (has_materials) mesh.material_of[kept] = mesh.material_of[i];
    ++kept;
  }
  mesh.triangles.resize(kept);
  mesh.polygons.resize(kept);
  if (has_normals) mesh.normal_corners.resize(kept);
  if (has_materials) mesh.material_of.resize(kept);
}

void check_mesh(const Mesh& mesh, const std::string& name) {
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec3 p = mesh.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw InputError(fmt::format("{}: vertex {}: coordinate is not finite", name, i));
  }
  const std::size_t nv = mesh.positions.size();
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const glm::uvec3 t = mesh.triangles[f];
    for (int j = 0; j < 3; ++j)
      if (t[j] >= nv)
        throw InputError(fmt::format(
            "{}: face {}: index {} out of range (the mesh has {} vertices)", name, f, t[j], nv));
  }
  for (std::size_t i = 0; i < mesh.normals.size(); ++i) {
    const glm::vec3 n = mesh.normals[i];
    if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z))
      throw InputError(fmt::format("{}: normal {}: component is not finite", name, i));
  }
  if (mesh.triangles.empty())
    throw InputError(mesh.degenerate ? fmt::format("{}: no triangles (all {} are degenerate)", name,
                                                   mesh.degenerate)
                                     : fmt::format("{}: no triangles", name));
}

namespace {

std::string read_file(const std::filesystem::path& path, const std::string& name) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) throw InputError(fmt::format("{}: no such file", name));
  if (std::filesystem::is_directory(status))
    throw InputError(fmt::format("{}: is a directory", name));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot be read", name));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw InputError(fmt::format("{}: cannot be read", name));
  std::string text = std::move(s).str();
  if (text.empty()) throw InputError(fmt::format("{}: empty file", name));
  return text;
}

std::size_t ply_type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

// Refuses a PLY whose header declares more elements than the body can hold, before Assimp
// allocates for them. An ASCII value takes at least two bytes ("0 "); a binary one its size.
void check_ply_header(const std::string& text, const std::string& name) {
  const std::size_t end = text.find("end_header");
  if (end == std::string::npos)
    throw InputError(fmt::format("{}: PLY header has no end_header", name));
  std::istringstream header(text.substr(0, end));
  std::string line, format;
  long double need = 0, per_element = 0, count = 0;
  auto flush = [&] { need += count * per_element; };
  while (std::getline(header, line)) {
    std::istringstream w(line);
    std::string word;
    w >> word;
    if (word == "format") {
      w >> format;
    } else if (word == "element") {
      flush();
      std::string what;
      w >> what >> count;
      per_element = 0;
    } else if (word == "property") {
      std::string type;
      w >> type;
      if (type == "list") {
        std::string count_type;
        w >> count_type;
        type = count_type;  // an empty list is the least a list can take
      }
      per_element += format == "ascii" ? 2 : std::max<std::size_t>(1, ply_type_size(type));
    }
  }
  flush();
  if (need > (long double)(text.size() - end))
    throw InputError(
        fmt::format("{}: PLY header declares more elements than the file's {} bytes "
                    "can hold",
                    name, text.size()));
}

// A binary STL states its triangle count at byte 80; each triangle takes 50 bytes.
void check_stl_header(const std::string& text, const std::string& name) {
  if (text.compare(0, 5, "solid") == 0 && text.find("facet") != std::string::npos) return;  // ASCII
  if (text.size() < 84) throw InputError(fmt::format("{}: truncated STL header", name));
  std::uint32_t n;
  std::memcpy(&n, text.data() + 80, 4);
  if (84 + 50ull * n > text.size())
    throw InputError(
        fmt::format("{}: STL header declares {} triangles, more than the file's {} "
                    "bytes can hold",
                    name, n, text.size()));
}

// Names the face and line of an OBJ index out of range, which Assimp reports without either.
// Indices count from 1; negative ones count back from the vertices read so far.
void check_obj_indices(const std::string& text, const std::string& name) {
  std::size_t total = 0;
  for (std::size_t pos = 0; pos < text.size();) {
    if (text.compare(pos, 2, "v ") == 0 || text.compare(pos, 2, "v\t") == 0) ++total;
    pos = text.find('\n', pos);
    if (pos == std::string::npos) break;
    ++pos;
  }
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0, face = 0, seen = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream w(line);
    std::string word;
    w >> word;
    if (word == "v") ++seen;
    if (word != "f") continue;
    for (std::string corner; w >> corner;) {
      long long i = 0;
      try {
        i = std::stoll(corner);  // "7/2/5": the position index comes first
      } catch (const std::exception&) {
        throw InputError(
            fmt::format("{}:{}: face {}: '{}' is not a vertex index", name, line_no, face, corner));
      }
      const long long resolved = i < 0 ? (long long)seen + i : i - 1;
      if (i == 0 || resolved < 0 || resolved >= (long long)total)
        throw InputError(
            fmt::format("{}:{}: face {}: index {} out of range (the mesh has {} vertices)", name,
                        line_no, face, i, total));
    }
    ++face;
  }
}

Mesh read_with_assimp(const std::string& text, const std::string& ext,
                      const std::filesystem::path& path, const std::string& name) {
  Assimp::Importer importer;
  if (!importer.IsExtensionSupported(ext))
    throw InputError(fmt::format("{}: unsupported mesh format '{}'", name, ext));
  if (ext == ".ply") check_ply_header(text, name);
  if (ext == ".stl") check_stl_header(text, name);
  if (ext == ".obj") check_obj_indices(text, name);
  // No aiProcess_Triangulate: polygons are fanned here, so that each keeps its identity.
  const aiScene* scene = importer.ReadFile(
      path.string(), aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure);
  if (!scene) throw InputError(fmt::format("{}: {}", name, importer.GetErrorString()));

  Mesh mesh;
  std::vector<int> material_slot(scene->mNumMaterials, -1);
  for (unsigned m = 0; m < scene->mNumMaterials; ++m) {
    const aiMaterial* mat = scene->mMaterials[m];
    aiString mat_name;
    mat->Get(AI_MATKEY_NAME, mat_name);
    if (std::strcmp(mat_name.C_Str(), AI_DEFAULT_MATERIAL_NAME) == 0) continue;
    Material out;
    aiColor3D c;
    if (mat->Get(AI_MATKEY_COLOR_AMBIENT, c) == AI_SUCCESS) out.ka = {c.r, c.g, c.b};
    if (mat->Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) out.kd = {c.r, c.g, c.b};
    if (mat->Get(AI_MATKEY_COLOR_SPECULAR, c) == AI_SUCCESS) out.ks = {c.r, c.g, c.b};
    float ns;
    if (mat->Get(AI_MATKEY_SHININESS, ns) == AI_SUCCESS && ns >= 0.f) out.ns = ns;
    material_slot[m] = int(mesh.materials.size());
    mesh.materials.push_back(out);
  }

  const bool all_normals = [&] {
    for (unsigned i = 0; i < scene->mNumMeshes; ++i)
      if (!scene->mMeshes[i]->HasNormals()) return false;
    return scene->mNumMeshes > 0;
  }();
  std::vector<std::uint32_t> corners;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const aiMesh* am = scene->mMeshes[i];
    const std::uint32_t base = std::uint32_t(mesh.positions.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D p = am->mVertices[v];
      mesh.positions.emplace_back(p.x, p.y, p.z);
      if (all_normals)
        mesh.normals.emplace_back(am->mNormals[v].x, am->mNormals[v].y, am->mNormals[v].z);
    }
    const int slot =
        am->mMaterialIndex < material_slot.size() ? material_slot[am->mMaterialIndex] : -1;
    const std::size_t first_triangle = mesh.triangles.size();
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices < 3) continue;  // points and lines are not surfaces
      corners.resize(face.mNumIndices);
      for (unsigned j = 0; j < face.mNumIndices; ++j) {
        if (face.mIndices[j] >= am->mNumVertices)
          throw InputError(
              fmt::format("{}: face {}: index {} out of range (the mesh has {} vertices)", name, f,
                          face.mIndices[j], am->mNumVertices));
        corners[j] = base + face.mIndices[j];
      }
      mesh.add_polygon(corners.data(), corners.size());
    }
    if (slot >= 0 || !mesh.material_of.empty()) {
      // Materials per triangle: earlier meshes without one get the scene's default later.
      mesh.material_of.resize(first_triangle, std::uint32_t(-1));
      mesh.material_of.resize(mesh.triangles.size(),
                              slot >= 0 ? std::uint32_t(slot) : std::uint32_t(-1));
    }
  }
  if (!mesh.material_of.empty()) mesh.material_of.resize(mesh.triangles.size(), std::uint32_t(-1));
  return mesh;
}

}  // namespace

Mesh load_mesh(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::string text = read_file(path, name);
  std::string ext = path.extension().string();
  for (auto& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  Mesh mesh =
      ext == ".off" ? detail::read_off(text, name) : read_with_assimp(text, ext, path, name);
  check_mesh(mesh, name);
  weld_positions(mesh);
  remove_degenerate(mesh);
  check_mesh(mesh, name);
  return mesh;
}

}  // namespace shadelab
