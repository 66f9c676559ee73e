#include "scene/objects.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "base/input.h"
#include "scene/animation.h"
#include "shadelab/error.h"
#include "shadelab/names.h"
#include "shadelab/shapes.h"

namespace shadelab {

namespace {

// A curve's control points, basis and radius (a number, or one a point).
void read_curve(TableReader& r, CubicCurve& curve) {
  curve.bezier = r.choice("basis", 0, {"bspline", "bezier"}) == 1;
  const toml::node* n = r.take("points");
  const toml::array* a = n ? n->as_array() : nullptr;
  if (!a) r.fail_value("points", "is needed: an array of [x, y, z] control points");
  std::vector<glm::dvec4> points;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::array* p = a->get(i)->as_array();
    glm::dvec4 q(0.0);
    bool ok = p && p->size() == 3;
    for (int k = 0; ok && k < 3; ++k) {
      if (auto x = p->get(std::size_t(k))->value_exact<std::int64_t>())
        q[k] = double(*x);
      else if (auto d = p->get(std::size_t(k))->value_exact<double>())
        q[k] = *d;
      else
        ok = false;
      ok = ok && std::isfinite(q[k]);
    }
    if (!ok) r.fail_value("points", fmt::format("[{}] must be an array of 3 finite numbers", i));
    points.push_back(q);
  }
  if (curve.bezier ? points.size() < 4 || (points.size() - 1) % 3 != 0 : points.size() < 4)
    r.fail_value("points", fmt::format("has {} points; {}", points.size(),
                                       curve.bezier ? "a Bézier curve needs 3k + 1 (4, 7, 10, …)"
                                                    : "a B-spline needs at least 4"));
  const toml::node* rn = r.node("radius");
  if (rn && rn->is_array()) {
    const toml::array* ra = rn->as_array();
    if (ra->size() != points.size())
      r.fail_value("radius", fmt::format("has {} radii for {} points", ra->size(), points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) {
      const toml::node* e = ra->get(i);
      const auto x = e->value<double>();
      if (!x || !std::isfinite(*x) || *x < 0)
        r.fail_value("radius", fmt::format("[{}] must be a number ≥ 0", i));
      points[i].w = *x;
    }
    r.take("radius");
  } else {
    const double radius = r.number("radius", 0.1);
    if (!(radius > 0)) r.fail_value("radius", "must be > 0");
    for (glm::dvec4& q : points) q.w = radius;
  }
  curve.points = std::move(points);
}

void read_shape(TableReader& r, const std::string& name, AnalyticShape& shape,
                ShapeBudget& generated) {
  const auto count = [&](std::string_view key, long long fallback, long long lo) {
    return int(r.integer(key, fallback, lo, 1 << 20));
  };
  const auto length = [&](std::string_view key, double fallback) {
    const double v = r.number(key, fallback);
    if (r.has(key) && !(v > 0.0)) r.fail_value(key, "must be > 0");
    return v;
  };
  const auto budget = [&](std::string_view key, double triangles) {
    generated.charge(r, key, triangles);
  };
  using Kind = AnalyticShape::Kind;
  if (name == "sphere") {
    shape.kind = Kind::Sphere;
    shape.radius = length("radius", 1.0);
    shape.stacks = count("stacks", 32, 2), shape.slices = count("slices", 64, 3);
    budget(r.has("slices") ? "slices" : "stacks", shape_triangles(shape));
  } else if (name == "torus") {
    shape.kind = Kind::Torus;
    shape.major = length("major", 1.0), shape.minor = length("minor", 0.25);
    shape.segments = count("segments", 64, 3), shape.sides = count("sides", 32, 3);
    budget(r.has("sides") ? "sides" : "segments", shape_triangles(shape));
  } else if (name == "plane") {
    shape.kind = Kind::Plane;
    shape.size = length("size", 10.0);
    shape.subdivisions = count("subdivisions", 1, 1);
    budget("subdivisions", shape_triangles(shape));
  } else if (name == "cube") {
    shape.kind = Kind::Cube;
    shape.size = length("size", 1.0);
  } else if (name == "teapot") {
    shape.kind = Kind::Teapot;
    shape.tessellation = count("tessellation", 8, 1);
    budget("tessellation", shape_triangles(shape));
  } else if (name == "curve") {
    shape.kind = Kind::Curve;
    read_curve(r, shape.curve);
    shape.segments = count("segments", 16, 1), shape.sides = count("sides", 12, 3);
    budget(r.has("sides") ? "sides" : "segments", shape_triangles(shape));
  }
}

// The terrain's generator, its parameters read and checked; run once the whole scene is valid.
std::function<Mesh()> read_terrain(TableReader& r, ShapeBudget& generated) {
  const double size = r.number("size", 10.0);
  if (r.has("size") && !(size > 0.0)) r.fail_value("size", "must be > 0");
  const int levels = int(r.integer("levels", 6, 1, 12));
  generated.charge(r, r.has("levels") ? "levels" : "shape", 2.0 * std::ldexp(1.0, 2 * levels));
  const double roughness = r.number("roughness", 0.5, 0.0, 1.0, "in [0, 1]");
  const long long seed = r.integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max());
  return [=] { return make_terrain(size, levels, roughness, std::uint64_t(seed)); };
}

// `generate` receives the generator of a shape's mesh, run only after the whole scene is read:
// a mistake further down costs no time, and the budget covers every shape before any is made.


// `morph_to = "file"` or `morph_to = { shape = …, … }`: read and checked here, generated later.
MorphSource read_morph(TableReader& r, std::size_t index, const Scene& scene,
                       const std::filesystem::path& base, ShapeBudget& generated) {
  MorphSource m;
  const toml::node* n = r.node("morph_to");
  m.where = fmt::format("{}:{}:{}: objects[{}].morph_to", scene.name, n->source().begin.line,
                        n->source().begin.column, index);
  if (n->is_string()) {
    const std::filesystem::path path = base / r.string("morph_to", "");
    Mesh mesh;
    try {
      mesh = load_mesh(path, nullptr);  // its textures are never shown: not decoded
    } catch (const InputError& e) {
      r.fail_key("morph_to", e.what());
    }
    m.generate = [mesh = std::move(mesh)]() mutable { return std::move(mesh); };
    return m;
  }
  const toml::table* t = r.table("morph_to");
  if (!t) r.fail_value("morph_to", "must be a mesh file or a table { shape = …, … }");
  TableReader shape_reader(scene.name, *t, fmt::format("objects[{}].morph_to", index));
  const std::vector<std::string>& shapes = shape_names();
  if (!shape_reader.has("shape")) shape_reader.fail_value("shape", "is needed");
  const std::string shape = shapes[shape_reader.choice("shape", 0, shapes)];
  if (shape == "terrain") {
    m.generate = read_terrain(shape_reader, generated);
  } else {
    AnalyticShape a;
    read_shape(shape_reader, shape, a, generated);
    m.generate = [a] { return tessellate(a); };
  }
  shape_reader.finish();
  return m;
}

}  // namespace

// The morph's target against the object's mesh: the same vertices and triangles, or an error
// at `morph_to` naming the first difference. Returns the target's positions.
std::vector<glm::vec3> check_morph(const Mesh& mesh, Mesh target, const std::string& where) {
  if (target.positions.size() != mesh.positions.size())
    throw InputError(fmt::format("{}: has {} vertices, the object {}: a morph needs the same "
                                 "vertices and triangles",
                                 where, target.positions.size(), mesh.positions.size()));
  if (target.triangles.size() != mesh.triangles.size())
    throw InputError(fmt::format("{}: has {} triangles, the object {}: a morph needs the same "
                                 "vertices and triangles",
                                 where, target.triangles.size(), mesh.triangles.size()));
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    if (target.triangles[t] != mesh.triangles[t]) {
      const glm::uvec3 a = target.triangles[t], b = mesh.triangles[t];
      throw InputError(fmt::format("{}: triangle {} is ({}, {}, {}), the object's ({}, {}, {}): a "
                                   "morph needs the same vertices and triangles",
                                   where, t, a.x, a.y, a.z, b.x, b.y, b.z));
    }
  return std::move(target.positions);
}

namespace {

// Whether every normal the file gives is its face's own (or zero): normals that say nothing a
// smooth surface could use — an STL's facet normals, a mesh exported flat.
bool normals_are_per_face(const Mesh& mesh) {
  constexpr double kSame = 0.9999;  // |cos| of the angle between the two: within ~0.8°
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const glm::uvec3 tri = mesh.triangles[t];
    const glm::dvec3 a(mesh.positions[tri.x]), b(mesh.positions[tri.y]), c(mesh.positions[tri.z]);
    const glm::dvec3 cross = glm::cross(b - a, c - a);
    const double area = glm::length(cross);
    if (!(area > 0.0)) continue;
    const glm::uvec3 corners = mesh.normal_corners.empty() ? tri : mesh.normal_corners[t];
    for (int j = 0; j < 3; ++j) {
      const glm::dvec3 n(mesh.normals[corners[j]]);
      const double len = glm::length(n);
      if (len > 0.0 && std::abs(glm::dot(n, cross)) < kSame * len * area) return false;
    }
  }
  return true;
}

}  // namespace

AutoNormals auto_normals(const Mesh& mesh, bool from_file, const std::filesystem::path& file) {
  if (!from_file) return {};
  if (mesh.normals.empty())
    return {NormalSource::Average, kNoNormalsCrease, "auto: the file has no normals"};
  if (lower_extension(file) == ".stl")
    return {NormalSource::Average, kPerFaceCrease, "auto: an STL's normals are its facets'"};
  if (normals_are_per_face(mesh))
    return {NormalSource::Average, kPerFaceCrease, "auto: the file's normals are its faces' own"};
  return {NormalSource::File, 180.0, ""};
}

namespace {

// An object's `normals` and `crease_angle`, checked against what it is (a mesh file, a shape,
// the terrain), "auto" resolved (auto_normals).
void read_normals(TableReader& r, Object& o, bool has_mesh, bool terrain, bool load) {
  o.normals = NormalSource(
      r.choice("normals", 5, {"average", "area", "angle", "file", "exact", "auto"}));
  if (o.normals == NormalSource::Exact && (has_mesh || terrain))
    r.fail_value("normals",
                 has_mesh ? "= \"exact\" needs a shape; a mesh has no exact surface (use \"file\")"
                          : "= \"exact\": the terrain has no exact surface normal");
  if (o.normals == NormalSource::File && !has_mesh)
    r.fail_value("normals", "= \"file\" needs a mesh file (a shape's own normals are \"exact\")");
  if (load && o.normals == NormalSource::File && o.mesh.normals.empty())
    r.fail_value("normals", "= \"file\", but the mesh file has no normals");
  o.crease_deg = r.number("crease_angle", 180.0, 0.0, 180.0, "in [0, 180] degrees");

  if (o.normals == NormalSource::Auto) {
    const AutoNormals a = auto_normals(o.mesh, has_mesh && load && !r.has("morph_to"),
                                       has_mesh ? r.string("mesh", "") : std::string());
    o.normals = a.source, o.normals_why = a.why;
    if (!r.has("crease_angle")) o.crease_deg = a.crease_deg;
  }
}

}  // namespace

// `load`: the object's geometry is loaded or generated; else only its settings are read.
namespace {

// An object's `material`: the scene material it names (−1: none, the file's own).
int read_material_name(TableReader& r, const Scene& scene) {
  if (!r.has("material")) {
    r.take("material");
    return -1;
  }
  const std::string name = r.string("material", "");
  const auto it = std::find(scene.material_names.begin(), scene.material_names.end(), name);
  if (it == scene.material_names.end())
    r.fail_value("material", fmt::format("names an unknown material '{}'{}", name,
                                         suggestion(name, scene.material_names)));
  return int(it - scene.material_names.begin());
}

// An object's translate, rotate and scale (one number or three).
TransformDesc read_transform(TableReader& r) {
  TransformDesc t;
  t.translate = r.vec3("translate", t.translate);
  t.rotate_deg = r.vec3("rotate", t.rotate_deg);
  if (r.has("scale")) {
    const toml::node* n = r.take("scale");
    t.scale = n->is_array() ? r.vec3("scale", glm::dvec3(1.0)) : glm::dvec3(r.number("scale", 1.0));
    if (const char* problem = scale_problem(t.scale)) r.fail_value("scale", problem);
  }
  return t;
}

}  // namespace

Object read_object(TableReader& r, std::size_t index, const Scene& scene,
                   const std::filesystem::path& base, ShapeBudget& generated, bool load,
                   std::function<Mesh()>& generate, MorphSource& morph) {
  Object o;
  o.where = r.location();
  const bool has_mesh = r.has("mesh"), has_shape = r.has("shape");
  if (has_mesh && has_shape) r.fail_value("shape", "cannot be given together with 'mesh'");
  std::string shape;
  const double generated_before = generated.used;
  if (has_mesh) {
    const std::string rel = r.string("mesh", "");
    const std::filesystem::path path = base / rel;
    o.label = fmt::format("objects[{}] ({})", index, rel);
    try {
      // A scene material replaces the file's: its textures would never be shown.
      if (load) o.mesh = load_mesh(path, r.has("material") ? nullptr : &generated.textures);
      o.triangles = load ? double(o.mesh.triangle_count()) : double(estimate_mesh_triangles(path));
    } catch (const InputError& e) {
      r.fail_key("mesh", e.what());
    }
  } else {
    const std::vector<std::string>& shapes = shape_names();
    if (!has_shape)
      throw InputError(fmt::format("{}: objects[{}] needs 'mesh' or 'shape'", scene.name, index));
    shape = shapes[r.choice("shape", 0, shapes)];
    o.label = fmt::format("objects[{}] ({})", index, shape);
    if (shape == "terrain") {
      generate = read_terrain(r, generated);
    } else {
      read_shape(r, shape, o.shape, generated);
      generate = [s = o.shape] { return tessellate(s); };
    }
    o.triangles = generated.used - generated_before;
    if (!load) generate = nullptr;
  }

  o.material = read_material_name(r, scene);

  read_normals(r, o, has_mesh, shape == "terrain", load);
  if (r.has("morph_to")) {
    if (o.normals == NormalSource::Exact || o.normals == NormalSource::File)
      r.fail_value("normals", fmt::format("= \"{}\" cannot follow a morph: its surface changes "
                                          "(the normals are averaged every frame)",
                                          o.normals == NormalSource::Exact ? "exact" : "file"));
    if (load)
      morph = read_morph(r, index, scene, base, generated);
    else
      r.take("morph_to");
    o.ease = Ease(r.choice("ease", 0, names_of<Ease>()));
  } else if (r.has("ease")) {
    r.fail_value("ease", "needs morph_to");
  }

  o.transform = read_transform(r);
  r.take("mesh");
  r.take("shape");
  r.finish();
  return o;
}

}  // namespace shadelab
