// The scene loader: TOML in, a validated Scene out. Every key is optional, every unknown key is
// an error, and every error names file:line:column and the key's path.
#include "shadelab/scene.h"

#include "shadelab/names.h"
#include "shadelab/animation.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "kDefaultSceneToml.h"
#include "shadelab/error.h"
#include "shadelab/input.h"
#include "shadelab/shapes.h"

namespace shadelab {

namespace {

// A shape may not ask for more triangles than this (≈ 5 GB of prepared geometry).
constexpr double kMaxShapeTriangles = 64.0 * 1024 * 1024;

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

// " (did you mean 'x'?)" when a known word is close to `word`, else "".
std::string suggestion(const std::string& word, const std::vector<std::string>& known) {
  std::size_t best = std::max<std::size_t>(2, word.size() / 3) + 1;
  std::string pick;
  for (const std::string& k : known) {
    const std::size_t d = edit_distance(word, k);
    if (d < best) best = d, pick = k;
  }
  return pick.empty() ? "" : fmt::format(" (did you mean '{}'?)", pick);
}

std::string join_quoted(const std::vector<std::string>& words) {
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i)
    s += (i ? (i + 1 == words.size() ? " or '" : ", '") : "'") + words[i] + "'";
  return s;
}

// Reads one TOML table: typed getters with defaults and checks, and at the end the unknown keys.
class TableReader {
 public:
  TableReader(const std::string& file, const toml::table& table, std::string path)
      : file_(file), table_(table), path_(std::move(path)) {}

  [[noreturn]] void fail_at(const toml::source_region& where, const std::string& what) const {
    throw InputError(
        fmt::format("{}:{}:{}: {}", file_, where.begin.line, where.begin.column, what));
  }
  // "camera.fov_y" or "lights[1].intensity"
  std::string key_path(std::string_view key) const {
    return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key);
  }
  // "file:l:c: camera.fov_y must be …" at the key's value — or, for a key left at its default
  // (a shape's default tessellation over the scene's budget), at the table that lacks it.
  [[noreturn]] void fail_value(std::string_view key, const std::string& what) const {
    fail_at(source_of(key), fmt::format("{} {}", key_path(key), what));
  }
  // "file:l:c: objects[0].mesh: …" at the key's value (or its table, as above).
  [[noreturn]] void fail_key(std::string_view key, const std::string& what) const {
    fail_at(source_of(key), fmt::format("{}: {}", key_path(key), what));
  }
  // "file:line:column" of the table itself.
  std::string location() const {
    return fmt::format("{}:{}:{}", file_, table_.source().begin.line,
                       table_.source().begin.column);
  }
  const toml::source_region& source_of(std::string_view key) const {
    const toml::node* n = table_.get(key);
    return n ? n->source() : table_.source();
  }

  const toml::node* take(std::string_view key) {
    known_.emplace_back(key);
    return table_.get(key);
  }
  bool has(std::string_view key) const { return table_.get(key) != nullptr; }
  const toml::node* node(std::string_view key) const { return table_.get(key); }

  double number(std::string_view key, double fallback) {
    const toml::node* n = take(key);
    if (!n) return fallback;
    if (auto i = n->value_exact<std::int64_t>()) return double(*i);
    if (auto d = n->value_exact<double>()) {
      if (!std::isfinite(*d)) fail_value(key, "must be a finite number");
      return *d;
    }
    fail_value(key, "must be a number");
  }
  double number(std::string_view key, double fallback, double lo, double hi, const char* range) {
    const double v = number(key, fallback);
    if (has(key) && !(v >= lo && v <= hi)) fail_value(key, fmt::format("must be {}", range));
    return v;
  }
  long long integer(std::string_view key, long long fallback, long long lo, long long hi) {
    const toml::node* n = take(key);
    if (!n) return fallback;
    const auto i = n->value_exact<std::int64_t>();
    if (!i) fail_value(key, "must be an integer");
    if (*i < lo || *i > hi)
      fail_value(key, fmt::format("must be an integer from {} to {}", lo, hi));
    return *i;
  }
  bool boolean(std::string_view key, bool fallback) {
    const toml::node* n = take(key);
    if (!n) return fallback;
    const auto b = n->value_exact<bool>();
    if (!b) fail_value(key, "must be true or false");
    return *b;
  }
  std::string string(std::string_view key, const std::string& fallback) {
    const toml::node* n = take(key);
    if (!n) return fallback;
    const auto s = n->value_exact<std::string>();
    if (!s) fail_value(key, "must be a string");
    return *s;
  }
  // One of `choices`; returns its position.
  int choice(std::string_view key, int fallback, const std::vector<std::string>& choices) {
    const toml::node* n = take(key);
    if (!n) return fallback;
    const auto s = n->value_exact<std::string>();
    if (!s) fail_value(key, fmt::format("must be one of {}", join_quoted(choices)));
    const auto it = std::find(choices.begin(), choices.end(), *s);
    if (it == choices.end())
      fail_value(key, fmt::format("must be one of {}, not '{}'{}", join_quoted(choices), *s,
                                  suggestion(*s, choices)));
    return int(it - choices.begin());
  }
  glm::dvec3 vec3(std::string_view key, glm::dvec3 fallback) {
    const toml::node* n = take(key);
    if (!n) return fallback;
    const toml::array* a = n->as_array();
    glm::dvec3 v;
    if (!a || a->size() != 3) fail_value(key, "must be an array of 3 numbers");
    for (int i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      if (auto x = e.value_exact<std::int64_t>())
        v[i] = double(*x);
      else if (auto d = e.value_exact<double>())
        v[i] = *d;
      else
        fail_value(key, "must be an array of 3 numbers");
      if (!std::isfinite(v[i])) fail_value(key, "must hold finite numbers");
    }
    return v;
  }
  glm::vec3 colour(std::string_view key, glm::vec3 fallback) {
    const glm::dvec3 v = vec3(key, glm::dvec3(fallback));
    if (has(key) && (v.x < 0 || v.y < 0 || v.z < 0)) fail_value(key, "must be ≥ 0");
    return glm::vec3(v);
  }
  const toml::table* table(std::string_view key) {
    const toml::node* n = take(key);
    if (n && !n->is_table()) fail_value(key, "must be a table");
    return n ? n->as_table() : nullptr;
  }
  const toml::array* array_of_tables(std::string_view key) {
    const toml::node* n = take(key);
    if (n && !n->is_array_of_tables())
      fail_value(key, fmt::format("must be an array of tables ([[{}]])", key));
    return n ? n->as_array() : nullptr;
  }

  void finish() const {
    for (auto&& [key, node] : table_) {
      const std::string k(key.str());
      if (std::find(known_.begin(), known_.end(), k) != known_.end()) continue;
      fail_at(key.source(), fmt::format("{}unknown key '{}'{}", path_.empty() ? "" : path_ + ": ",
                                        k, suggestion(k, known_)));
    }
  }

 private:
  const std::string& file_;
  const toml::table& table_;
  std::string path_;
  std::vector<std::string> known_;
};

// [[camera.keys]]: frame (in the animation's), and eye and/or look_at; in frame order.
void read_camera_keys(TableReader& camera, const std::string& file, Animation& animation) {
  const toml::array* a = camera.array_of_tables("keys");
  if (!a) return;
  for (std::size_t i = 0; i < a->size(); ++i) {
    TableReader r(file, *a->get(i)->as_table(), fmt::format("camera.keys[{}]", i));
    CameraKey k;
    if (!r.has("frame")) r.fail_value("frame", "is needed: the frame the key is at");
    k.frame = int(r.integer("frame", 0, 0, animation.frames - 1));
    if (!animation.camera_keys.empty() && k.frame <= animation.camera_keys.back().frame)
      r.fail_value("frame", fmt::format("must come after the previous key's {}",
                                        animation.camera_keys.back().frame));
    k.has_eye = r.has("eye"), k.has_look_at = r.has("look_at");
    if (!k.has_eye && !k.has_look_at) r.fail_value("frame", "has a key without eye or look_at");
    k.eye = r.vec3("eye", k.eye);
    k.look_at = r.vec3("look_at", k.look_at);
    r.finish();
    animation.camera_keys.push_back(k);
  }
}

void read_camera(TableReader& r, CameraDesc& c, const std::string& file, Animation& animation) {
  c.eye = r.vec3("eye", c.eye);
  c.look_at = r.vec3("look_at", c.look_at);
  c.up = r.vec3("up", c.up);
  c.fov_y_deg = r.number("fov_y", c.fov_y_deg);
  c.near = r.number("near", c.near, 0.0, HUGE_VAL, "≥ 0");
  c.fit = r.boolean("fit", c.fit);
  read_camera_keys(r, file, animation);
  if (c.fit && !animation.camera_keys.empty())
    r.fail_value("fit", "cannot frame a camera that follows keys");
  r.finish();
  const CameraProblem problem = camera_problem(c);
  if (!problem.what) return;
  // At the key the problem is about, or at the one the file gives that makes it so.
  for (const char* key : {problem.key, "look_at", "eye", "up", "fov_y"})
    if (r.has(key)) r.fail_at(r.node(key)->source(), fmt::format("camera: {}", problem.what));
  throw InputError(fmt::format("camera: {}", problem.what));
}

void read_animation(TableReader& r, Animation& a) {
  a.frames = int(r.integer("frames", a.frames, 1, 100000));
  a.fps = r.number("fps", a.fps, 1e-3, 1e6, "in [0.001, 10⁶]");
  r.finish();
}

void read_image(TableReader& r, ImageSettings& im) {
  im.width = int(r.integer("width", im.width, 1, kMaxImageSide));
  im.height = int(r.integer("height", im.height, 1, kMaxImageSide));
  im.background = r.colour("background", im.background);
  r.finish();
}

void read_render(TableReader& r, RenderSettings& s) {
  s.core = Core(r.choice("core", int(s.core), names_of<Core>()));
  s.shading = ShadingMode(r.choice("shading", int(s.shading), names_of<ShadingMode>()));
  s.specular = SpecularModel(r.choice("specular", int(s.specular), names_of<SpecularModel>()));
  s.interp = Interp(r.choice("interp", int(s.interp), names_of<Interp>()));
  s.bvh_quality =
      BvhQuality(r.choice("bvh_quality", int(s.bvh_quality), names_of<BvhQuality>()));
  s.two_sided = r.boolean("two_sided", s.two_sided);
  const long long spp = r.integer("spp", s.spp, 1, kMaxSpp);
  if (const char* problem = spp_problem(spp)) r.fail_value("spp", problem);
  s.spp = int(spp);
  s.threads = int(r.integer("threads", s.threads, 0, 1024));
  r.finish();
}

Material read_material(TableReader& r) {
  Material m;
  m.ka = r.colour("ka", m.ka);
  m.kd = r.colour("kd", m.kd);
  m.ks = r.colour("ks", m.ks);
  m.ns = float(r.number("ns", m.ns, 0.0, 1e6, "≥ 0 (and at most 1e6)"));
  r.finish();
  return m;
}

LightDesc read_light(TableReader& r) {
  LightDesc l;
  l.directional = r.choice("type", 0, {"point", "directional"}) == 1;
  l.intensity = r.colour("intensity", l.intensity);
  if (l.directional) {
    l.direction = r.vec3("direction", l.direction);
    if (!(glm::length(l.direction) > 0.0)) r.fail_value("direction", "must not be zero");
  } else {
    l.position = r.vec3("position", l.position);
    const glm::dvec3 c = r.vec3("attenuation", glm::dvec3(l.attenuation));
    if (r.has("attenuation") && (c.x < 0 || c.y < 0 || c.z < 0 || c.x + c.y + c.z <= 0))
      r.fail_value("attenuation", "must be ≥ 0 with at least one coefficient > 0");
    l.attenuation = glm::vec3(c);
  }
  r.finish();
  return l;
}

// Reads a shape's parameters into `shape`.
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
// What an object morphs to (`morph_to`): its mesh's generator, run once the whole scene is
// read, and where the key is, for the check that the two meshes match.
struct MorphSource {
  std::function<Mesh()> generate;
  std::string where;  // "file:line:column: objects[i].morph_to"
};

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
  const std::vector<std::string> shapes = {"sphere", "torus", "plane", "teapot", "terrain",
                                           "curve"};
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

// What normals = "auto" means for a mesh: the author's normals where the file gives them (and
// `from_file` — a loaded mesh file whose surface does not change), else the notes' average.
NormalSource auto_normals(const Mesh& mesh, bool from_file) {
  return from_file && !mesh.normals.empty() ? NormalSource::File : NormalSource::Average;
}

// `load`: the object's geometry is loaded or generated; else only its settings are read.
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
    const std::vector<std::string> shapes = {"sphere", "torus",   "plane", "cube",
                                             "teapot", "terrain", "curve"};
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

  if (r.has("material")) {
    const std::string name = r.string("material", "");
    const auto it = std::find(scene.material_names.begin(), scene.material_names.end(), name);
    if (it == scene.material_names.end())
      r.fail_value("material", fmt::format("names an unknown material '{}'{}", name,
                                           suggestion(name, scene.material_names)));
    o.material = int(it - scene.material_names.begin());
  } else {
    r.take("material");
  }

  o.normals = NormalSource(
      r.choice("normals", 5, {"average", "area", "angle", "file", "exact", "auto"}));
  if (o.normals == NormalSource::Exact && (has_mesh || shape == "terrain"))
    r.fail_value("normals",
                 has_mesh ? "= \"exact\" needs a shape; a mesh has no exact surface (use \"file\")"
                          : "= \"exact\": the terrain has no exact surface normal");
  if (o.normals == NormalSource::File && !has_mesh)
    r.fail_value("normals", "= \"file\" needs a mesh file (a shape's own normals are \"exact\")");
  if (load && o.normals == NormalSource::File && o.mesh.normals.empty())
    r.fail_value("normals", "= \"file\", but the mesh file has no normals");
  o.crease_deg = r.number("crease_angle", 180.0, 0.0, 180.0, "in [0, 180] degrees");

  if (o.normals == NormalSource::Auto)
    o.normals = auto_normals(o.mesh, has_mesh && load && !r.has("morph_to"));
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

  o.transform.translate = r.vec3("translate", o.transform.translate);
  o.transform.rotate_deg = r.vec3("rotate", o.transform.rotate_deg);
  if (r.has("scale")) {
    const toml::node* n = r.take("scale");
    o.transform.scale =
        n->is_array() ? r.vec3("scale", glm::dvec3(1.0)) : glm::dvec3(r.number("scale", 1.0));
    const glm::dvec3 s = o.transform.scale;
    if (s.x == 0.0 || s.y == 0.0 || s.z == 0.0) r.fail_value("scale", "must not be zero");
  }
  r.take("mesh");
  r.take("shape");
  r.finish();
  return o;
}

}  // namespace

void retessellate(Object& o, int t) {
  if (set_resolution(o.shape, t)) o.mesh = tessellate(o.shape);
}

const char* spp_problem(long long spp) {
  const long long k = std::llround(std::sqrt(double(spp)));
  if (spp < 1 || spp > kMaxSpp || k * k != spp)
    return "must be a perfect square from 1 to 256 (1, 4, 9, 16, …)";
  return nullptr;
}

bool Scene::animated() const { return animation.frames > 1; }

std::size_t Scene::triangle_count() const {
  std::size_t n = 0;
  for (const Object& o : objects) n += o.mesh.triangle_count();
  return n;
}

Scene parse_scene(const std::string& text, const std::string& name,
                  const std::filesystem::path& base, const SceneLimits& limits) {
  check_toml_key_depth(text, name);
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: {}", name, e.source().begin.line,
                                 e.source().begin.column, printable(e.description())));
  }
  Scene scene;
  scene.name = name;
  ShapeBudget generated{0.0, limits.max_generated_triangles};
  TableReader top(name, root, "");
  scene.ambient = top.colour("ambient", scene.ambient);
  if (const toml::table* t = top.table("animation")) {
    TableReader r(name, *t, "animation");
    read_animation(r, scene.animation);
  }
  if (const toml::table* t = top.table("camera")) {
    TableReader r(name, *t, "camera");
    read_camera(r, scene.camera, name, scene.animation);
    // The camera must be one at every frame of its path.
    for (int f = 0; f < scene.animation.frames && !scene.animation.camera_keys.empty(); ++f)
      if (const CameraProblem p = camera_problem(camera_at(scene, f)); p.what)
        r.fail_value("keys", fmt::format("put the camera where it cannot be at frame {}: {}", f,
                                         p.what));
  }
  if (const toml::table* t = top.table("image")) {
    TableReader r(name, *t, "image");
    read_image(r, scene.image);
  }
  if (const toml::table* t = top.table("render")) {
    TableReader r(name, *t, "render");
    read_render(r, scene.render);
  }
  if (const toml::table* t = top.table("materials")) {
    for (auto&& [key, node] : *t) {
      const std::string mname(key.str());
      const std::string path = fmt::format("materials.{}", mname);
      if (!node.is_table())
        throw InputError(fmt::format("{}:{}:{}: {} must be a table", name, node.source().begin.line,
                                     node.source().begin.column, path));
      TableReader r(name, *node.as_table(), path);
      scene.material_names.push_back(mname);
      scene.materials.push_back(read_material(r));
    }
  }
  if (const toml::array* a = top.array_of_tables("lights")) {
    for (std::size_t i = 0; i < a->size(); ++i) {
      TableReader r(name, *a->get(i)->as_table(), fmt::format("lights[{}]", i));
      scene.lights.push_back(read_light(r));
    }
  }
  std::vector<std::function<Mesh()>> generators;
  std::vector<MorphSource> morphs;
  if (const toml::array* a = top.array_of_tables("objects")) {
    generators.resize(a->size());
    morphs.resize(a->size());
    for (std::size_t i = 0; i < a->size(); ++i) {
      TableReader r(name, *a->get(i)->as_table(), fmt::format("objects[{}]", i));
      const bool load = !limits.load_geometry || limits.load_geometry(i);
      scene.objects.push_back(
          read_object(r, i, scene, base, generated, load, generators[i], morphs[i]));
    }
  }
  top.finish();
  for (const Object& o : scene.objects)
    scene.warnings.insert(scene.warnings.end(), o.mesh.warnings.begin(), o.mesh.warnings.end());
  for (std::size_t i = 0; i < generators.size(); ++i) {
    if (generators[i]) scene.objects[i].mesh = generators[i]();
    if (morphs[i].generate)
      scene.objects[i].morph_to =
          check_morph(scene.objects[i].mesh, morphs[i].generate(), morphs[i].where);
  }
  // A scene read in part (limits.load_geometry) cannot see all its bounds: its reader frames it.
  if (scene.camera.fit && !limits.load_geometry) fit_camera(scene);
  return scene;
}

WorldBounds world_bounds(const Object& o) {
  WorldBounds b;
  const glm::dmat4 m = object_to_world(o.transform);
  for (const glm::vec3& p : o.mesh.positions) {
    const glm::dvec3 w(m * glm::dvec4(glm::dvec3(p), 1.0));
    b.lo = glm::min(b.lo, w), b.hi = glm::max(b.hi, w);
  }
  return b;
}

void fit_camera(Scene& scene) {
  glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (const Object& o : scene.objects) {
    const WorldBounds b = world_bounds(o);
    lo = glm::min(lo, b.lo), hi = glm::max(hi, b.hi);
  }
  if (!(lo.x <= hi.x)) return;
  CameraDesc& c = scene.camera;
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * glm::length(hi - lo), 1e-9 * glm::length(centre) + 1e-30);
  const double tan_y = std::tan(c.fov_y_deg * 3.14159265358979323846 / 360.0);
  const double aspect = double(scene.image.width) / double(scene.image.height);
  const double half = std::atan(std::min(tan_y, aspect * tan_y));
  const glm::dvec3 direction = glm::normalize(c.eye - c.look_at);
  c.look_at = centre;
  c.eye = centre + direction * (radius / std::sin(half));
}

bool is_model_file(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  for (const char* e : {".obj", ".ply", ".stl", ".off", ".gltf", ".glb"})
    if (ext == e) return true;
  return false;
}

Scene model_scene(const std::filesystem::path& path) {
  Scene scene;
  scene.name = path.string();
  Object o;
  o.label = fmt::format("objects[0] ({})", path.filename().string());
  o.where = path.string();
  o.mesh = load_mesh(path);
  o.normals = auto_normals(o.mesh, true);
  o.triangles = double(o.mesh.triangle_count());
  scene.warnings = o.mesh.warnings;
  scene.objects.push_back(std::move(o));
  CameraDesc& c = scene.camera;
  c.look_at = glm::dvec3(0.0);
  c.eye = glm::dvec3(0.4, 0.3, 1.0);
  c.fit = true;
  fit_camera(scene);
  // The rig, in the camera's frame: right, up and back (towards the eye).
  const glm::dvec3 back = glm::normalize(c.eye - c.look_at);
  const glm::dvec3 right = glm::normalize(glm::cross(c.up, back));
  const glm::dvec3 up = glm::cross(back, right);
  const double distance = glm::length(c.eye - c.look_at);
  LightDesc key, fill;
  key.position = c.eye + distance * glm::normalize(0.8 * up - 0.6 * right);
  key.intensity = glm::vec3(0.75f);
  fill.position = c.eye + distance * glm::normalize(0.8 * right - 0.2 * up);
  fill.intensity = glm::vec3(0.3f);
  scene.lights = {key, fill};
  return scene;
}

Scene load_scene(const std::filesystem::path& path) { return load_scene(path, SceneLimits{}); }

Scene load_scene(const std::filesystem::path& path, const SceneLimits& limits) {
  const std::string name = path.string();
  return parse_scene(read_regular_file(path, name, kMaxSceneBytes, "a scene"), name,
                     path.parent_path(), limits);
}

Scene default_scene(const SceneLimits& limits) {
  return parse_scene(kDefaultSceneToml, "<default scene>", ".", limits);
}


}  // namespace shadelab
