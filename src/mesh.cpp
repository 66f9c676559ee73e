#include "shadelab/mesh.h"

#include <cmath>
#include <cstring>
#include <unordered_map>

#include <fmt/format.h>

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

}  // namespace shadelab
