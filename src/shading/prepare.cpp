#include "shadelab/prepare.h"
#include "shading/shading.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "shadelab/error.h"
#include "shadelab/normals.h"
#include "shadelab/scene.h"
#include "shadelab/texture.h"
#include "shadelab/transform.h"

#include "base/parallel.h"
#include "tile/tiles.h"

namespace shadelab {

Lighting make_lighting(const Scene& scene, const RenderOptions& options) {
  const glm::dvec3 eye = scene.camera.eye;
  Lighting l;
  l.ambient = scene.ambient;
  l.specular = options.specular;
  l.two_sided = options.two_sided;
  for (const LightDesc& d : scene.lights) {
    Light light;
    light.directional = d.directional;
    light.intensity = d.intensity;
    light.attenuation = d.attenuation;
    if (d.directional)
      light.to_light = glm::vec3(-glm::normalize(d.direction));
    else
      light.position = glm::vec3(d.position - eye);
    light.shadows = d.shadows;
    if (d.shadows) light.shadow_index = l.shadow_lights++;
    l.lights.push_back(light);
  }
  return l;
}

namespace {

// Frees a vector's memory (`v = {}` would assign an empty initializer list and keep it).
template <class T>
void free_vector(std::vector<T>& v) {
  std::vector<T>().swap(v);
}

// One object's triangles as appended: where they start, and which of the object's triangles
// each one is (`kept` empty when none was dropped: triangle i is the object's i).
struct Appended {
  std::size_t first_vertex, first_triangle, count;
  std::vector<std::uint32_t> kept;
  std::size_t source(std::size_t i) const { return kept.empty() ? i : kept[i]; }
};

// A textured material's two parts (prepare.h): lit white without specular, and the specular.
Material lit_white(Material m) {
  m.ka = m.kd = glm::vec3(1.f), m.ks = glm::vec3(0.f);
  return m;
}
Material specular_only(Material m) {
  m.ka = m.kd = glm::vec3(0.f);
  return m;
}

// The ground's texture (add_ground), lit as the scene lights it: its material's albedo near the
// model (kGroundAlbedo, over a metered rig's exposure: place_light_rig),
// and from kGroundFadeFrom of its half-width out to kGroundFadeTo a smoothstep to the reflectance
// that makes the unshadowed ground the background's colour, so that the ground fades into the
// background and its edge does not frame the picture. The light a texel gets is the model's
// ambient and diffuse terms for ka = kd = 1 (illuminate), so that the fade is the colour the
// shading core then makes of it. Texel (tx, ty) lies over the plane's point
// (tx / (N − 1) − ½, 0, ½ − ty / (N − 1)), as the mesh's texture coordinates say.
std::shared_ptr<const Texture> ground_fade(const PreparedScene& ps, const Object& ground,
                                           const glm::dvec3& eye) {
  constexpr int N = kGroundTexture;
  const glm::dmat4 m = object_to_world(ground.transform);
  const glm::vec3 n(
      glm::normalize(glm::dvec3(glm::transpose(glm::inverse(m)) * glm::dvec4(0.0, 1.0, 0.0, 0.0))));
  const Material white = lit_white(Material{});
  const glm::vec3 albedo =
      ground.mesh.materials.empty() ? glm::vec3(kGroundAlbedo) : ground.mesh.materials[0].kd;
  std::vector<glm::vec3> rgb(std::size_t(N) * N);
  for (int ty = 0; ty < N; ++ty)
    for (int tx = 0; tx < N; ++tx) {
      const double x = double(tx) / (N - 1) - 0.5, z = 0.5 - double(ty) / (N - 1);
      const double r = 2.0 * std::sqrt(x * x + z * z);  // 1 at the middle of an edge
      const double t =
          std::clamp((r - kGroundFadeFrom) / (kGroundFadeTo - kGroundFadeFrom), 0.0, 1.0);
      const double s = t * t * (3.0 - 2.0 * t);
      const glm::vec3 P(glm::dvec3(m * glm::dvec4(x, 0.0, z, 1.0)) - eye);
      const glm::vec3 e = illuminate(white, ps.lighting, P, n);
      glm::vec3& k = rgb[std::size_t(ty) * N + std::size_t(tx)];
      for (int c = 0; c < 3; ++c)  // without light the fade goes to black
        k[c] = float((1.0 - s) * double(albedo[c]) +
                     s * (e[c] > 0.f ? double(ps.background[c]) / double(e[c]) : 0.0));
    }
  return std::make_shared<const Texture>(Texture::from_linear(N, N, rgb));
}

// An object's own materials (a mesh file's): they join the scene's in the order its triangles
// first use them, each with its texture, and its corners get their texture coordinates.
void append_file_materials(PreparedScene& ps, const Object& o, const Appended& a, bool mirrored,
                           const glm::dvec3& eye, std::vector<int>& file_material_slot) {
  std::uint32_t* const material = ps.material_of.data() + a.first_triangle;
  // The file's materials join the scene's in the order the triangles first use them.
  for (std::size_t i = 0; i < a.count; ++i) {
    const std::uint32_t file_material = o.mesh.material_of[a.source(i)];
    if (file_material == std::uint32_t(-1)) continue;
    int& slot = file_material_slot[file_material];
    if (slot < 0) {
      slot = int(ps.materials.size());
      ps.materials.push_back(o.mesh.materials[file_material]);
      std::shared_ptr<const Texture> texture;
      if (file_material < o.mesh.textures.size()) texture = o.mesh.textures[file_material];
      if (!texture && o.ground) texture = ground_fade(ps, o, eye);
      if (texture) {
        ps.materials.back().texture = int(ps.textures.size());
        ps.textures.push_back(std::move(texture));
      }
    }
    material[i] = std::uint32_t(slot);
  }
  // Texture coordinates for the corners, when the object's materials have textures.
  const bool textured = o.ground || std::any_of(o.mesh.textures.begin(), o.mesh.textures.end(),
                                                [](const auto& t) { return bool(t); });
  if (textured && !o.mesh.uvs.empty()) {
    ps.corner_uv.resize(3 * (a.first_triangle + a.count));  // earlier objects' (0, 0)
    for (std::size_t i = 0; i < a.count; ++i) {
      glm::uvec3 c = o.mesh.uv_corner(a.source(i));
      if (mirrored) std::swap(c.y, c.z);
      for (int j = 0; j < 3; ++j) ps.corner_uv[3 * (a.first_triangle + i) + j] = o.mesh.uvs[c[j]];
    }
  }
}

// Appends one object's vertices (camera-relative) and its triangles (less those degenerate in
// float), in parallel where the order allows.
Appended append_object(PreparedScene& ps, const Object& o, const glm::dvec3& eye,
                       std::uint32_t default_material, std::vector<int>& file_material_slot,
                       int threads) {
  const glm::dmat4 m = object_to_world(o.transform);
  const bool mirrored = glm::determinant(glm::dmat3(m)) < 0.0;  // keeps front faces in front
  const std::size_t nv = o.mesh.positions.size(), nt = o.mesh.triangles.size();
  Appended a{ps.positions.size(), ps.triangles.size(), 0, {}};
  ps.positions.resize(a.first_vertex + nv);
  glm::vec3* const positions = ps.positions.data() + a.first_vertex;
  parallel_for(threads, std::ptrdiff_t(nv), [&](std::ptrdiff_t i) {
    const glm::dvec3 w = glm::dvec3(m * glm::dvec4(glm::dvec3(o.mesh.positions[i]), 1.0));
    positions[i] = glm::vec3(w - eye);
  });
  // Far from the eye two corners can round to one float: such a triangle is never seen.
  const std::uint32_t base = std::uint32_t(a.first_vertex);
  const auto moved = [&](std::size_t i) {
    glm::uvec3 t = o.mesh.triangles[i] + glm::uvec3(base);
    if (mirrored) std::swap(t.y, t.z);
    return t;
  };
  std::vector<std::uint8_t> dropped(nt);
  const auto is_dropped = [&](std::ptrdiff_t i) {
    const glm::uvec3 t = moved(std::size_t(i));
    dropped[i] = is_degenerate(ps.positions[t.x], ps.positions[t.y], ps.positions[t.z]);
    return dropped[i] != 0;
  };
  const std::size_t degenerate = parallel_count(threads, std::ptrdiff_t(nt), is_dropped);
  ps.degenerate += degenerate;
  a.count = nt - degenerate;
  if (degenerate > 0) {
    a.kept.reserve(a.count);
    for (std::size_t i = 0; i < nt; ++i)
      if (!dropped[i]) a.kept.push_back(std::uint32_t(i));
  }
  ps.triangles.resize(a.first_triangle + a.count);
  ps.material_of.resize(a.first_triangle + a.count, default_material);
  glm::uvec3* const triangles = ps.triangles.data() + a.first_triangle;
  parallel_for(threads, std::ptrdiff_t(a.count),
               [&](std::ptrdiff_t i) { triangles[i] = moved(a.source(i)); });
  std::uint32_t* const material = ps.material_of.data() + a.first_triangle;
  if (o.material >= 0) {
    std::fill(material, material + a.count, std::uint32_t(o.material));
  } else if (!o.mesh.material_of.empty()) {
    append_file_materials(ps, o, a, mirrored, eye, file_material_slot);
  }
  return a;
}

// The object's shading vertices, appended to ps.vertex_normals and ps.shade_corners.
void append_normals(PreparedScene& ps, const Object& o, const Appended& a, int threads) {
  const std::size_t nt = a.count;
  const bool mirrored = glm::determinant(glm::dmat3(object_to_world(o.transform))) < 0.0;
  // The object's triangles in prepared space, indexed from its first vertex, and its positions:
  // the prepared scene's own arrays when the object is all of them (no copy), else copies.
  const bool whole = a.first_vertex == 0 && a.first_triangle == 0 &&
                     ps.triangles.size() == nt;
  std::vector<glm::uvec3> tris_copy;
  std::vector<glm::vec3> positions_copy;
  if (!whole) {
    tris_copy.resize(nt);
    const std::uint32_t base = std::uint32_t(a.first_vertex);
    for (std::size_t i = 0; i < nt; ++i)
      tris_copy[i] = ps.triangles[a.first_triangle + i] - glm::uvec3(base);
    positions_copy.assign(ps.positions.begin() + std::ptrdiff_t(a.first_vertex),
                          ps.positions.end());
  }
  const std::vector<glm::uvec3>& tris = whole ? ps.triangles : tris_copy;
  const std::vector<glm::vec3>& positions = whole ? ps.positions : positions_copy;

  CornerNormals cn;
  if (o.normals == NormalSource::File || o.normals == NormalSource::Exact) {
    const glm::dmat3 nm = normal_matrix(object_to_world(o.transform));
    std::vector<glm::vec3> normals;
    normals.reserve(o.mesh.normals.size());
    for (const glm::vec3& n : o.mesh.normals) normals.emplace_back(nm * glm::dvec3(n));
    std::vector<glm::uvec3> corners(nt);
    for (std::size_t i = 0; i < nt; ++i) {
      corners[i] = o.mesh.normal_corner(a.source(i));
      if (mirrored) std::swap(corners[i].y, corners[i].z);
    }
    cn = given_normals(positions, tris, std::move(normals), corners);
  } else {
    std::vector<std::uint32_t> polygons_copy;
    if (!a.kept.empty()) {
      polygons_copy.resize(nt);
      for (std::size_t i = 0; i < nt; ++i) polygons_copy[i] = o.mesh.polygons[a.kept[i]];
    }
    cn = smooth_normals(positions, tris, a.kept.empty() ? o.mesh.polygons : polygons_copy,
                        o.normals, o.crease_deg, threads);
  }
  const std::uint32_t nbase = std::uint32_t(ps.vertex_normals.size());
  if (nbase == 0 && ps.shade_corners.empty()) {  // the first object: taken as it is
    ps.vertex_normals = std::move(cn.normals);
    ps.shade_corners = std::move(cn.corners);
    return;
  }
  ps.vertex_normals.insert(ps.vertex_normals.end(), cn.normals.begin(), cn.normals.end());
  ps.shade_corners.reserve(ps.shade_corners.size() + cn.corners.size());
  for (const glm::uvec3& c : cn.corners) ps.shade_corners.push_back(c + glm::uvec3(nbase));
}


// With the eye at the origin, which side of a triangle's plane the eye is on is one sign for the
// whole triangle: dot(Ng, v0) > 0 means the eye sees its back.
bool seen_from_behind(const PreparedScene& ps, std::size_t t) {
  const glm::uvec3 tri = ps.triangles[t];
  const glm::dvec3 a(ps.positions[tri.x]), b(ps.positions[tri.y]), c(ps.positions[tri.z]);
  return glm::dot(glm::cross(b - a, c - a), a) > 0.0;
}

// Flat: the model once per triangle, at its centroid, with the normal of the side seen, under
// `lighting`, into `colour` (and a textured material's specular part into `specular`).
void prepare_flat(PreparedScene& ps, const Lighting& lighting, std::vector<glm::vec3>& colour,
                  std::vector<glm::vec3>& specular, int threads) {
  const std::ptrdiff_t nt = std::ptrdiff_t(ps.triangles.size());
  const bool two_sided = lighting.two_sided;
  colour.resize(nt);
  if (!ps.textures.empty()) specular.assign(nt, glm::vec3(0.f));
  // Every thread that evaluates the model flushes denormals, as the cores' threads do.
  parallel_for_flushed(threads, nt, [&](std::ptrdiff_t t) {
    const glm::uvec3 tri = ps.triangles[t];
    const glm::vec3 centroid =
        (ps.positions[tri.x] + ps.positions[tri.y] + ps.positions[tri.z]) / 3.f;
    glm::vec3 n = face_normal(ps, std::uint32_t(t));
    if (two_sided && seen_from_behind(ps, t)) n = -n;
    const Material& m = ps.materials[ps.material_of[t]];
    if (m.texture < 0) {
      colour[t] = illuminate(m, lighting, centroid, n);
    } else {
      colour[t] = illuminate(lit_white(m), lighting, centroid, n);
      specular[t] = illuminate(specular_only(m), lighting, centroid, n);
    }
  });
}

// Which faces the eye sees from behind, with two-sided lighting (empty without).
std::vector<std::uint8_t> find_back_faces(const PreparedScene& ps, int threads) {
  if (!ps.lighting.two_sided) return {};
  const std::ptrdiff_t nt = std::ptrdiff_t(ps.triangles.size());
  std::vector<std::uint8_t> back(nt);
  parallel_for(threads, nt, [&](std::ptrdiff_t t) { back[t] = seen_from_behind(ps, t); });
  return back;
}

// Phong: each triangle's corner normals, and the normal's sign per face as a float, so that the
// shading core's gathers of them vectorise.
// (Gouraud with shadows keeps the corner normals too: the occlusion rays start from them.)
void prepare_phong(PreparedScene& ps, int threads) {
  const std::vector<std::uint8_t> back = find_back_faces(ps, threads);
  const std::ptrdiff_t nt = std::ptrdiff_t(ps.triangles.size());
  ps.cache.face_sign.resize(nt);
  ps.cache.corner_normal.resize(3 * std::size_t(nt));
  parallel_for(threads, nt, [&](std::ptrdiff_t t) {
    ps.cache.face_sign[t] = !back.empty() && back[t] ? -1.f : 1.f;
    for (int j = 0; j < 3; ++j)
      ps.cache.corner_normal[3 * t + j] = ps.vertex_normals[ps.shade_corners[t][j]];
  });
}

// Gouraud: the model once per shading vertex — at the position of a triangle corner that uses
// it, with that corner's material, and with −N only for vertices of faces seen from behind —
// then given to every triangle corner, so that a sample reads its triangle's three colours.
void prepare_gouraud(PreparedScene& ps, const Lighting& lighting, std::vector<glm::vec3>& colour,
                     std::vector<glm::vec3>& specular, int threads) {
  const std::vector<std::uint8_t> back_facing = find_back_faces(ps, threads);
  const std::size_t nt = ps.triangles.size(), ns = ps.vertex_normals.size();
  const bool two_sided = !back_facing.empty();
  std::vector<std::uint32_t> where(ns, std::uint32_t(-1));  // a corner t·3 + j using it
  std::vector<std::uint8_t> needs(ns, 0);                   // bit 0: front, bit 1: back
  for (std::size_t t = 0; t < nt; ++t)
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t s = ps.shade_corners[t][j];
      if (where[s] == std::uint32_t(-1)) where[s] = std::uint32_t(3 * t + j);
      needs[s] |= two_sided && back_facing[t] ? 2 : 1;
    }
  std::vector<glm::vec3> front(ns), back(two_sided ? ns : 0);
  parallel_for_flushed(threads, std::ptrdiff_t(ns), [&](std::ptrdiff_t s) {
    if (where[s] == std::uint32_t(-1)) return;
    const std::uint32_t t = where[s] / 3;
    const glm::vec3 P = ps.positions[ps.triangles[t][where[s] % 3]];
    const Material& m = ps.materials[ps.material_of[t]];
    if (needs[s] & 1) front[s] = illuminate(m, lighting, P, ps.vertex_normals[s]);
    if (needs[s] & 2) back[s] = illuminate(m, lighting, P, -ps.vertex_normals[s]);
  });
  // A lit vertex is a (shading vertex, material) pair: a corner whose triangle's material is not
  // that of the first triangle at its vertex (faces of two materials meet there) is lit with its
  // own material.
  // A textured material's corners are lit apart, in its two parts.
  colour.resize(3 * nt);
  if (!ps.textures.empty()) specular.assign(3 * nt, glm::vec3(0.f));
  parallel_for_flushed(threads, std::ptrdiff_t(nt), [&](std::ptrdiff_t t) {
    const bool from_behind = two_sided && back_facing[t];
    const std::vector<glm::vec3>& c = from_behind ? back : front;
    const std::uint32_t material = ps.material_of[std::size_t(t)];
    const Material& m = ps.materials[material];
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t s = ps.shade_corners[t][j];
      if (m.texture >= 0) {
        const glm::vec3 N = from_behind ? -ps.vertex_normals[s] : ps.vertex_normals[s];
        const glm::vec3 P = ps.positions[ps.triangles[t][j]];
        colour[3 * t + j] = illuminate(lit_white(m), lighting, P, N);
        specular[3 * t + j] = illuminate(specular_only(m), lighting, P, N);
      } else if (ps.material_of[where[s] / 3] == material) {
        colour[3 * t + j] = c[s];
      } else {
        const glm::vec3 N = from_behind ? -ps.vertex_normals[s] : ps.vertex_normals[s];
        colour[3 * t + j] =
            illuminate(ps.materials[material], lighting, ps.positions[ps.triangles[t][j]], N);
      }
    }
  });
}

// ps.cache.shadow_lit from the shadowing lights' layers: a triangle's face (flat) or three
// corners (Gouraud), colour and specular part.
void mark_shadow_lit(PreparedScene& ps, int threads) {
  const std::size_t nt = ps.triangles.size(), per = ps.mode == ShadingMode::Flat ? 1 : 3;
  const std::size_t lights = ps.cache.shadow_colour.size();
  ps.cache.shadow_lit.assign(lights, std::vector<char>(nt, 0));
  for (std::size_t l = 0; l < lights; ++l) {
    const std::vector<glm::vec3>& colour = ps.cache.shadow_colour[l];
    const std::vector<glm::vec3>& specular = ps.cache.shadow_specular[l];
    std::vector<char>& lit = ps.cache.shadow_lit[l];
    const auto any = [&](const std::vector<glm::vec3>& layer, std::size_t t) {
      if (layer.empty()) return false;
      for (std::size_t j = 0; j < per; ++j)
        if (layer[per * t + j] != glm::vec3(0.f)) return true;
      return false;
    };
    parallel_for(threads, std::ptrdiff_t(nt), [&](std::ptrdiff_t t) {
      lit[std::size_t(t)] = char(any(colour, std::size_t(t)) || any(specular, std::size_t(t)));
    });
  }
}

// The lights as layers for the modes that light ahead (flat, Gouraud): layer 0 the ambient and
// every light that casts no shadow; then one layer a shadowing light, that light alone, which
// the shading core scales by each sample's visibility of it.
std::vector<Lighting> lighting_layers(const Lighting& lighting) {
  std::vector<Lighting> layers(1 + std::size_t(lighting.shadow_lights), lighting);
  for (Lighting& l : layers) l.lights.clear();
  for (std::size_t i = 1; i < layers.size(); ++i) layers[i].ambient = glm::vec3(0.f);
  for (const Light& light : lighting.lights)
    layers[std::size_t(light.shadow_index + 1)].lights.push_back(light);
  return layers;
}

// The shading mode's arrays: flat's and Gouraud's per layer (lighting_layers), Phong's normals.
void prepare_mode(PreparedScene& ps, int threads) {
  if (ps.mode == ShadingMode::Phong) {
    prepare_phong(ps, threads);
  } else {
    const std::vector<Lighting> layers = lighting_layers(ps.lighting);
    const auto run = [&](const Lighting& l, std::vector<glm::vec3>& colour,
                         std::vector<glm::vec3>& specular) {
      if (ps.mode == ShadingMode::Flat)
        prepare_flat(ps, l, colour, specular, threads);
      else
        prepare_gouraud(ps, l, colour, specular, threads);
    };
    std::vector<glm::vec3>& colour = ps.mode == ShadingMode::Flat ? ps.cache.face_colour : ps.cache.corner_colour;
    std::vector<glm::vec3>& specular =
        ps.mode == ShadingMode::Flat ? ps.cache.face_specular : ps.cache.corner_specular;
    run(layers[0], colour, specular);
    ps.cache.shadow_colour.resize(layers.size() - 1);
    ps.cache.shadow_specular.resize(layers.size() - 1);
    for (std::size_t i = 1; i < layers.size(); ++i)
      run(layers[i], ps.cache.shadow_colour[i - 1], ps.cache.shadow_specular[i - 1]);
    mark_shadow_lit(ps, threads);
    if (ps.mode == ShadingMode::Gouraud && ps.lighting.shadow_lights > 0) prepare_phong(ps, threads);
  }
  // Past this point the colours and normals are per corner: the shading vertices go.
  free_vector(ps.vertex_normals);
  free_vector(ps.shade_corners);
}

// Refuses a scene too large or too small for float arithmetic: beyond kMaxSceneSpan across, or
// seen from further than that, the triangle tests' products overflow (Embree's Phong hits went
// NaN at 1e15, every hit vanished at 1e20; the scanline core's at 1e20); below kMinSceneSpan
// they vanish into denormals (Embree's hits were lost at 1e-15, wrong at 1e-12).
void check_scale(const std::string& name, const Bounds& box) {
  if (!(box.lo.x <= box.hi.x)) return;  // no vertices
  const glm::dvec3 lo(box.lo), hi(box.hi);
  const double across = glm::length(hi - lo);
  const double far = glm::length(glm::max(glm::abs(lo), glm::abs(hi)));  // from the eye
  if (across >= kMinSceneSpan && across <= kMaxSceneSpan && far <= kMaxSceneSpan) return;
  throw InputError(fmt::format(
      "{}: the scene is {:.3g} units across and reaches {:.3g} from the eye; shadelab renders "
      "scenes {:g} to {:g} units across and within {:g} of the eye, where a float's products "
      "neither overflow nor vanish: scale it (an object's scale, or the model's units)",
      name, across, far, kMinSceneSpan, kMaxSceneSpan, kMaxSceneSpan));
}

// prepare(), and with `release` (the same scene) each object's mesh freed once prepared.
PreparedScene prepare_scene(const Scene& scene, const RenderOptions& options, Scene* release) {
  const int threads = resolve_threads(options.threads);  // normals and evaluation obey it
  PreparedScene ps;
  ps.mode = options.shading;
  ps.spp = options.spp;
  ps.shadow_maps = shadow_map_settings(options);
  ps.background = scene.image.background;
  const glm::dvec3 eye = scene.camera.eye;
  ps.lighting = make_lighting(scene, options);
  ps.objects = scene.objects.size();

  ps.materials = scene.materials;
  const std::uint32_t default_material = std::uint32_t(ps.materials.size());
  ps.materials.push_back(Material{});

  // Every object's vertices, and one more: Embree loads the last vertex as 16 bytes, and reads
  // these arrays in place when there is room (RaycastCore).
  std::size_t vertices = 1, triangles = 0;
  for (const Object& o : scene.objects)
    vertices += o.mesh.positions.size(), triangles += o.mesh.triangles.size();
  ps.positions.reserve(vertices);
  ps.triangles.reserve(triangles);
  ps.material_of.reserve(triangles);

  const bool needs_normals = ps.mode != ShadingMode::Flat;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    ps.object_first.push_back(std::uint32_t(ps.triangles.size()));
    std::vector<int> file_material_slot(o.mesh.materials.size(), -1);
    const Appended a = append_object(ps, o, eye, default_material, file_material_slot, threads);
    if (needs_normals) append_normals(ps, o, a, threads);
    if (release) release->objects[i].mesh = Mesh{};
  }

  ps.object_first.push_back(std::uint32_t(ps.triangles.size()));
  if (!ps.corner_uv.empty()) ps.corner_uv.resize(3 * ps.triangles.size());  // later objects' (0, 0)
  if (ps.triangles.size() > kMaxTriangles || ps.positions.size() > kMaxTriangles ||
      ps.vertex_normals.size() > kMaxTriangles)
    throw RunError(fmt::format("{}: {} triangles and {} vertices; a frame takes at most {} of each",
                               scene.name, ps.triangles.size(), ps.positions.size(),
                               kMaxTriangles));
  const Bounds box = bounds_of(ps.positions);
  check_scale(scene.name, box);
  const double near = near_distance(scene.camera, box);
  ps.camera = make_camera_frame(scene.camera, scene.image.width, scene.image.height, near);

  prepare_mode(ps, threads);
  return ps;
}

}  // namespace

Bounds bounds_of(const std::vector<glm::vec3>& positions) {
  Bounds b;
  for (const glm::vec3& p : positions) b.lo = glm::min(b.lo, p), b.hi = glm::max(b.hi, p);
  return b;
}

double near_distance(const CameraDesc& camera, const Bounds& b) {
  if (camera.near > 0.0) return camera.near;
  if (!(b.lo.x <= b.hi.x)) return kNearFraction;  // no vertices: the diagonal is taken as 1
  return kNearFraction * glm::length(glm::dvec3(b.hi) - glm::dvec3(b.lo));
}

ShadowMapSettings shadow_map_settings(const RenderOptions& o) {
  return {o.shadow_map, o.shadow_bias, o.shadow_slope_bias, o.shadow_filter, o.shadow_pcf};
}

PreparedScene prepare(const Scene& scene, const RenderOptions& options) {
  return prepare_scene(scene, options, nullptr);
}

PreparedScene prepare_and_release(Scene& scene, const RenderOptions& options) {
  return prepare_scene(scene, options, &scene);
}

}  // namespace shadelab
