// Mesh import through Assimp (STL, glTF and the formats shadelab does not read itself), run only
// inside the importer process (importer_main.cpp): a crash, a hang or an allocation storm in
// Assimp ends that process, not shadelab. The pre-checks refuse a header that declares more
// than its file can hold.
#include "assimp_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <new>
#include <sstream>

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <assimp/Importer.hpp>

#include "shadelab/error.h"

namespace shadelab {

namespace {

// A binary STL states its triangle count at byte 80 and takes 50 bytes a triangle; an ASCII one
// starts with "solid". A binary file may start with "solid" too: it is binary when its size is
// exactly what its count says (as Assimp decides).
void check_stl_header(const std::string& text, const std::string& name) {
  if (text.size() >= 84) {
    std::uint32_t n;
    std::memcpy(&n, text.data() + 80, 4);
    if (84 + 50ull * n == text.size()) return;     // binary, and whole
    if (text.compare(0, 5, "solid") == 0) return;  // ASCII
    if (84 + 50ull * n > text.size())
      throw InputError(
          fmt::format("{}: STL header declares {} triangles, more than the file's {} "
                      "bytes can hold",
                      name, n, text.size()));
    return;
  }
  if (text.compare(0, 5, "solid") == 0) return;
  throw InputError(fmt::format("{}: truncated STL header", name));
}

// A material of the file as the model's: its colours, glTF's metallic-roughness mapped (the
// docs/scene-format.md's mapping), and its base-colour texture's file ("" for none).
Material material_of(const aiMaterial* mat, const std::filesystem::path& path, std::string& file) {
  Material out;
  aiColor3D c;
  if (mat->Get(AI_MATKEY_COLOR_AMBIENT, c) == AI_SUCCESS) out.ka = {c.r, c.g, c.b};
  if (mat->Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) out.kd = {c.r, c.g, c.b};
  if (mat->Get(AI_MATKEY_COLOR_SPECULAR, c) == AI_SUCCESS) out.ks = {c.r, c.g, c.b};
  float ns;
  if (mat->Get(AI_MATKEY_SHININESS, ns) == AI_SUCCESS && ns >= 0.f) out.ns = ns;
  // glTF's metallic-roughness model: the base colour is the diffuse and ambient reflectance of
  // the dielectric part; the specular is 4 % grey for a dielectric and the base colour for a
  // metal; the exponent is Blinn–Phong's match to a GGX lobe of α = roughness²,
  // n = 2/α² − 2, in [1, 1024].
  float metallic = 0.f, roughness = 1.f;
  if (mat->Get(AI_MATKEY_METALLIC_FACTOR, metallic) == AI_SUCCESS) {
    mat->Get(AI_MATKEY_ROUGHNESS_FACTOR, roughness);
    metallic = std::clamp(metallic, 0.f, 1.f);
    const float alpha = std::max(roughness * roughness, 1e-3f);
    glm::vec3 base = out.kd;
    aiColor4D b;
    if (mat->Get(AI_MATKEY_BASE_COLOR, b) == AI_SUCCESS) base = {b.r, b.g, b.b};
    out.kd = out.ka = base * (1.f - metallic);
    out.ks = glm::vec3(0.04f * (1.f - metallic)) + base * metallic;
    out.ns = std::clamp(2.f / (alpha * alpha) - 2.f, 1.f, 1024.f);
  }
  // The base-colour texture: glTF's (Assimp gives it as DIFFUSE too) or another format's; a path
  // relative to the model's directory, "*N" for the file's embedded image N, or kEmptyTexture.
  aiString texture;
  file.clear();
  if (mat->GetTexture(aiTextureType_DIFFUSE, 0, &texture) != AI_SUCCESS) {
  } else if (texture.length == 0) {
    file = Mesh::kEmptyTexture;  // an embedded image of no bytes: glTF's, as Assimp gives it
  } else {
    file = texture.C_Str();
    // Files written on Windows name their textures with backslashes (".\\wood.jpg").
    if (file[0] != '*') std::replace(file.begin(), file.end(), '\\', '/');
    if (file[0] != '*' && std::filesystem::path(file).is_relative())
      file = (path.parent_path() / file).lexically_normal().string();
  }
  return out;
}

// The scene's materials (but Assimp's default) and textures into `mesh`; returns each
// material's slot in mesh.materials (-1: the default's).
std::vector<int> read_materials(const aiScene* scene, const std::filesystem::path& path,
                                const std::string& name, Mesh& mesh) {
  std::vector<int> material_slot(scene->mNumMaterials, -1);
  for (unsigned m = 0; m < scene->mNumMaterials; ++m) {
    const aiMaterial* mat = scene->mMaterials[m];
    aiString mat_name;
    mat->Get(AI_MATKEY_NAME, mat_name);
    if (std::strcmp(mat_name.C_Str(), AI_DEFAULT_MATERIAL_NAME) == 0) continue;
    std::string file;
    const Material out = material_of(mat, path, file);
    material_slot[m] = int(mesh.materials.size());
    mesh.materials.push_back(out);
    mesh.texture_files.push_back(file);
    mesh.material_names.emplace_back(mat_name.C_Str());
  }
  bool any_texture = false;
  for (const std::string& f : mesh.texture_files) any_texture = any_texture || !f.empty();
  if (!any_texture) mesh.texture_files.clear();
  // Embedded images, as their encoded bytes (PNG, JPEG): the parent decodes them.
  for (unsigned t = 0; t < scene->mNumTextures && any_texture; ++t) {
    const aiTexture* tex = scene->mTextures[t];
    if (tex->mHeight != 0)
      throw InputError(fmt::format("{}: embedded texture {} is raw texels, not an image file", name, t));
    mesh.embedded.emplace_back(reinterpret_cast<const char*>(tex->pcData), tex->mWidth);
  }
  return material_slot;
}

// The scene's meshes, pre-transformed, appended to `mesh`: vertices (normals when every mesh
// has them, texture coordinates when a texture needs them), polygons fanned, and per triangle
// its material's slot.
void read_geometry(const aiScene* scene, const std::vector<int>& material_slot,
                   const std::string& name, Mesh& mesh) {
  const bool all_normals = [&] {
    for (unsigned i = 0; i < scene->mNumMeshes; ++i)
      if (!scene->mMeshes[i]->HasNormals()) return false;
    return scene->mNumMeshes > 0;
  }();
  // Texture coordinates where a texture needs them (a mesh without gets (0, 0)).
  const bool uvs = !mesh.texture_files.empty();
  std::vector<std::uint32_t> corners;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const aiMesh* am = scene->mMeshes[i];
    const std::uint32_t base = std::uint32_t(mesh.positions.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D p = am->mVertices[v];
      mesh.positions.emplace_back(p.x, p.y, p.z);
      if (all_normals)
        mesh.normals.emplace_back(am->mNormals[v].x, am->mNormals[v].y, am->mNormals[v].z);
      if (uvs)
        mesh.uvs.push_back(am->HasTextureCoords(0)
                               ? glm::vec2(am->mTextureCoords[0][v].x, am->mTextureCoords[0][v].y)
                               : glm::vec2(0.f));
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
}

}  // namespace

Mesh read_with_assimp(const std::string& text, const std::string& ext,
                      const std::filesystem::path& path, const std::string& name) {
  Assimp::Importer importer;
  if (!importer.IsExtensionSupported(ext))
    throw InputError(fmt::format("{}: unsupported mesh format '{}'", name, ext));
  // shadelab reads these itself (src/mesh/: off.cpp, ply.cpp, obj.cpp) and never sends them here.
  if (ext == ".ply" || ext == ".off" || ext == ".obj")
    throw InputError(fmt::format("{}: '{}' is read by shadelab, not the importer", name, ext));
  if (ext == ".stl") check_stl_header(text, name);
  // No aiProcess_Triangulate: polygons are fanned here, so that each keeps its identity.
  const aiScene* scene = importer.ReadFile(
      path.string(), aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure);
  if (!scene) {
    const std::string why = importer.GetErrorString();
    // Assimp catches an allocation failure and reports its what(): the importer's memory limit.
    if (why.find("bad_alloc") != std::string::npos) throw std::bad_alloc();
    throw InputError(fmt::format("{}: {}", name, why.empty() ? "Assimp cannot read it" : why));
  }

  Mesh mesh;
  const std::vector<int> material_slot = read_materials(scene, path, name, mesh);
  read_geometry(scene, material_slot, name, mesh);
  return mesh;
}

}  // namespace shadelab
