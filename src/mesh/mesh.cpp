#include "shadelab/mesh.h"

#include <cmath>
#include <cstring>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "shadelab/error.h"

namespace shadelab {

void Mesh::reserve(std::size_t vertices, std::size_t triangle_count, bool with_normals) {
  positions.reserve(vertices);
  if (with_normals) normals.reserve(vertices);
  triangles.reserve(triangle_count);
  polygons.reserve(triangle_count);
}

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
  // An open-addressing table of welded indices (linear probing, at most half full): no
  // allocation a position, as std::unordered_map's nodes cost (it was 30 % of generating a
  // 4M-triangle sphere). Positions keep the order of their first occurrence.
  const std::size_t n = mesh.positions.size();
  std::size_t size = 16;
  int shift = 64 - 4;  // a slot is the hash's top log2(size) bits (Fibonacci hashing)
  while (size < 2 * n) size *= 2, --shift;
  constexpr std::uint32_t kEmpty = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> table(size, kEmpty);
  const auto bits = [](const glm::vec3& p) {
    std::uint32_t b[3];
    std::memcpy(b, &p, sizeof b);
    return std::array<std::uint32_t, 3>{b[0], b[1], b[2]};
  };
  std::vector<std::uint32_t> remap(n);
  std::vector<glm::vec3> welded;
  welded.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 p = mesh.positions[i] + glm::vec3(0.f);  // -0 and +0 are one position
    const auto b = bits(p);
    // Whole coordinates have all-zero low mantissa bits: the mix keeps the top bits.
    const std::uint64_t h = ((std::uint64_t(b[0]) << 32 | b[1]) ^ (std::uint64_t(b[2]) * 0xC2B2AE3Du)) *
                            0x9E3779B97F4A7C15ull;
    std::size_t slot = std::size_t(h >> shift);
    for (;; slot = (slot + 1) & (size - 1)) {
      const std::uint32_t w = table[slot];
      if (w == kEmpty) {
        table[slot] = remap[i] = std::uint32_t(welded.size());
        welded.push_back(p);
        break;
      }
      if (bits(welded[w]) == b) {
        remap[i] = w;
        break;
      }
    }
  }
  if (!mesh.normals.empty() && mesh.normal_corners.empty()) mesh.normal_corners = mesh.triangles;
  if (!mesh.uvs.empty() && mesh.uv_corners.empty()) mesh.uv_corners = mesh.triangles;
  for (auto& t : mesh.triangles) t = {remap[t.x], remap[t.y], remap[t.z]};
  mesh.positions = std::move(welded);
}

void remove_degenerate(Mesh& mesh) {
  std::size_t kept = 0;
  const bool has_normals = !mesh.normal_corners.empty();
  const bool has_uvs = !mesh.uv_corners.empty();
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
    if (has_uvs) mesh.uv_corners[kept] = mesh.uv_corners[i];
    if (has_materials) mesh.material_of[kept] = mesh.material_of[i];
    ++kept;
  }
  mesh.triangles.resize(kept);
  mesh.polygons.resize(kept);
  if (has_normals) mesh.normal_corners.resize(kept);
  if (has_uvs) mesh.uv_corners.resize(kept);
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
