// Both production cores against the oracle renderer (tests/oracle/), which shares no code with
// them: random scenes from a seeded generator — 1–4 objects (open height fields with planar
// quads, closed octahedra), several materials per object from the "file", textured and not,
// scene materials, mirroring and non-uniform scales; point lights (with attenuation, clamped
// where it would brighten) and directional ones; spp 1 and 4; portrait, landscape and square
// images; every shading mode, both specular models, one- and two-sided lighting; the notes'
// normals (averaged by polygon, by area, by angle, with a crease angle) or the file's.
//
// Every pixel must match within kTolerance, except pixels with a sample within 10⁻⁴
// (barycentric) of a triangle's edge or at a depth tie, where two renderers may rightly see
// different triangles; their count is bounded and printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include <fmt/format.h>

#include "oracle/oracle.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "util.h"

namespace shadelab {
namespace {

// |core − oracle| per channel, absolute plus relative: float against double, camera-relative
// against world space, a specular power up to 60 amplifying the rounding of R·V.
constexpr double kAbsolute = 1e-3, kRelative = 1e-3;

struct Rng {
  std::mt19937 gen;
  explicit Rng(unsigned seed) : gen(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen); }
  bool chance(double p) { return uniform(0, 1) < p; }
  glm::vec3 colour(double hi) {
    return glm::vec3(float(uniform(0, hi)), float(uniform(0, hi)), float(uniform(0, hi)));
  }
  glm::dvec3 unit() {
    for (;;) {
      const glm::dvec3 v(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
      const double l = glm::length(v);
      if (l > 0.1 && l <= 1) return v / l;
    }
  }
};

Material random_material(Rng& r) {
  Material m;
  m.ka = r.colour(0.5), m.kd = r.colour(0.8), m.ks = r.chance(0.3) ? glm::vec3(0.f) : r.colour(0.6);
  m.ns = float(r.uniform(1, 60));
  return m;
}

// An n×n height field over [−1, 1]²; `flat` fields are cut into planar quads (two triangles,
// one polygon), the others into triangles of their own.
Mesh height_field(Rng& r, bool flat) {
  Mesh m;
  const int n = r.integer(3, 5);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      m.positions.emplace_back(float(-1 + 2.0 * i / (n - 1)), float(-1 + 2.0 * j / (n - 1)),
                               flat ? 0.f : float(r.uniform(-0.4, 0.4)));
  const auto at = [n](int i, int j) { return std::uint32_t(j * n + i); };
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const std::uint32_t q[4] = {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
      if (flat) {
        m.add_polygon(q, 4);
      } else {
        const std::uint32_t a[3] = {q[0], q[1], q[2]}, b[3] = {q[0], q[2], q[3]};
        m.add_polygon(a, 3);
        m.add_polygon(b, 3);
      }
    }
  return m;
}

Mesh octahedron() {
  Mesh m;
  m.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const std::uint32_t faces[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                     {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& f : faces) m.add_polygon(f, 3);
  return m;
}

std::shared_ptr<const Texture> random_texture(Rng& r) {
  const int w = r.integer(2, 4), h = r.integer(2, 4);
  std::vector<glm::vec3> texels;
  for (int i = 0; i < w * h; ++i) texels.push_back(r.colour(1.0));
  return std::make_shared<Texture>(Texture::from_linear(w, h, texels));
}

Object random_object(Rng& r, Scene& s) {
  Object o;
  o.label = "random";
  const bool flat = r.chance(0.3);
  o.mesh = r.chance(0.5) ? height_field(r, flat) : octahedron();
  Mesh& m = o.mesh;
  // The file's materials, one a triangle, some textured, with texture coordinates a vertex.
  const int file_materials = r.integer(0, 3);
  for (int i = 0; i < file_materials; ++i) {
    m.materials.push_back(random_material(r));
    m.textures.push_back(r.chance(0.5) ? random_texture(r) : nullptr);
  }
  if (file_materials > 0) {
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
      m.material_of.push_back(std::uint32_t(r.integer(0, file_materials - 1)));
    for (std::size_t v = 0; v < m.positions.size(); ++v)
      m.uvs.emplace_back(float(r.uniform(-1, 2)), float(r.uniform(-1, 2)));
  }
  if (r.chance(0.2) && !s.materials.empty()) o.material = r.integer(0, int(s.materials.size()) - 1);
  // Normals: the file's (random, unit), or the notes' with a weighting and perhaps a crease.
  const int kind = r.integer(0, 4);
  if (kind == 0) {
    o.normals = NormalSource::File;
    for (std::size_t v = 0; v < m.positions.size(); ++v) m.normals.emplace_back(r.unit());
  } else {
    const bool own_polygons = !flat;  // area and angle weights: each triangle its own polygon
    o.normals = !own_polygons || kind == 1 ? NormalSource::Average
                : kind == 2               ? NormalSource::Area
                                          : NormalSource::Angle;
    if (r.chance(0.3)) o.crease_deg = r.uniform(20, 70);
  }
  TransformDesc& t = o.transform;
  t.translate = glm::dvec3(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
  t.rotate_deg = glm::dvec3(r.uniform(-180, 180), r.uniform(-180, 180), r.uniform(-180, 180));
  t.scale = glm::dvec3(r.uniform(0.7, 1.4), r.uniform(0.7, 1.4), r.uniform(0.7, 1.4));
  if (r.chance(0.3)) t.scale.x = -t.scale.x;  // mirroring
  o.triangles = double(m.triangles.size());
  return o;
}

SceneFile random_scene(unsigned seed) {
  Rng r(seed);
  SceneFile file;
  Scene& s = file.scene;
  s.name = fmt::format("random scene {}", seed);
  s.ambient = r.colour(0.3);
  const int sizes[3][2] = {{24, 40}, {40, 24}, {32, 32}};
  const int pick = r.integer(0, 2);
  s.image.width = sizes[pick][0], s.image.height = sizes[pick][1];
  s.image.background = r.colour(0.2);
  file.render.spp = r.chance(0.5) ? 1 : 4;
  file.render.shading = ShadingMode(r.integer(0, 2));
  file.render.specular = r.chance(0.5) ? SpecularModel::Phong : SpecularModel::Blinn;
  file.render.two_sided = r.chance(0.8);
  file.render.threads = 1;
  for (int i = r.integer(0, 2); i > 0; --i) {
    s.material_names.push_back(fmt::format("m{}", i));
    s.materials.push_back(random_material(r));
  }
  for (int i = r.integer(1, 3); i > 0; --i) {
    LightDesc l;
    l.directional = r.chance(0.4);
    l.position = 5.0 * r.unit();
    l.direction = r.unit();
    l.intensity = r.colour(1.0);
    // c0 below 1 near the light: 1/(c0 + …) would brighten; the model clamps it to 1.
    l.attenuation = glm::vec3(float(r.uniform(0.05, 1)), float(r.uniform(0, 0.3)),
                              float(r.uniform(0, 0.05)));
    s.lights.push_back(l);
  }
  for (int i = r.integer(1, 4); i > 0; --i) s.objects.push_back(random_object(r, s));
  for (;;) {  // the eye anywhere round the scene, its forward direction away from up
    const glm::dvec3 dir = r.unit();
    if (std::abs(dir.y) < 0.85) {
      s.camera.eye = 3.6 * dir;
      break;
    }
  }
  s.camera.look_at = glm::dvec3(r.uniform(-0.3, 0.3), r.uniform(-0.3, 0.3), r.uniform(-0.3, 0.3));
  s.camera.fov_y_deg = r.uniform(35, 55);
  return file;
}

struct Outcome {
  int checked = 0, excluded = 0, off = 0, covered = 0;
  double worst = 0;
};

Outcome against_oracle(const SceneFile& file, const oracle::Image& want, Core core) {
  const Scene& s = file.scene;
  const PreparedScene ps = prepare(file);
  const Image got = render_frame(ps, FrameOptions().with_core(core).with_threads(1)).image;
  Outcome o;
  for (int y = 0; y < s.image.height; ++y)
    for (int x = 0; x < s.image.width; ++x) {
      const std::size_t p = std::size_t(y) * s.image.width + x;
      if (want.ambiguous[p] > 0) {
        ++o.excluded;
        continue;
      }
      ++o.checked;
      o.covered += want.pixels[p] != glm::dvec3(s.image.background);
      bool bad = false;
      for (int c = 0; c < 3; ++c) {
        const double e = std::abs(double(got.at(x, y)[c]) - want.pixels[p][c]);
        o.worst = std::max(o.worst, e / (kAbsolute + kRelative * std::abs(want.pixels[p][c])));
        bad = bad || e > kAbsolute + kRelative * std::abs(want.pixels[p][c]);
      }
      if (bad && o.off < 3)
        ADD_FAILURE() << s.name << ": " << name_of(core) << " pixel " << x << ", " << y << ": ("
                      << got.at(x, y).x << ", " << got.at(x, y).y << ", " << got.at(x, y).z
                      << ") against the oracle's (" << want.pixels[p].x << ", " << want.pixels[p].y
                      << ", " << want.pixels[p].z << ")";
      o.off += bad;
    }
  return o;
}

TEST(Oracle, BothCoresMatchAnIndependentRendererOnRandomScenes) {
  constexpr unsigned kScenes = 300;
  Outcome total;
  int modes[3] = {0, 0, 0};
  for (unsigned seed = 1; seed <= kScenes; ++seed) {
    const SceneFile s = random_scene(seed);
    ++modes[int(s.render.shading)];
    const oracle::Image want = oracle::render(s);
    for (Core core : {Core::Raycast, Core::Scanline}) {
      const Outcome o = against_oracle(s, want, core);
      EXPECT_EQ(o.off, 0) << s.scene.name << " (" << name_of(s.render.shading) << ", "
                          << name_of(core) << ")";
      total.checked += o.checked, total.excluded += o.excluded, total.off += o.off;
      total.covered += o.covered;
      total.worst = std::max(total.worst, o.worst);
    }
  }
  // Every mode was drawn, most pixels were held to the oracle, and the excluded ones are few.
  for (int m : modes) EXPECT_GT(m, 50);
  EXPECT_GT(total.checked, 200000);
  EXPECT_LT(double(total.excluded), 0.1 * (total.checked + total.excluded));
  EXPECT_GT(total.covered, total.checked / 4);  // the objects fill the view, mostly
  std::printf("oracle: %d pixels checked (%d on an object), %d excluded (a sample within 1e-4 of "
              "an edge or at a depth tie), worst %.3f of the tolerance\n",
              total.checked, total.covered, total.excluded, total.worst);
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The camera's frame as DESIGN defines it, computed here: forward to look_at, right = forward × up,
// up = right × forward.
struct Frame {
  glm::dvec3 eye, forward, right, up;
};
Frame frame_of(const CameraDesc& c) {
  Frame f;
  f.eye = c.eye;
  f.forward = glm::normalize(c.look_at - c.eye);
  f.right = glm::normalize(glm::cross(f.forward, c.up));
  f.up = glm::cross(f.right, f.forward);
  return f;
}

// The signed distance from the frustum's side plane (the side along `axis` at half-angle tan
// `t`) to p: negative inside.
double side_distance(const Frame& f, const glm::dvec3& axis, double t, const glm::dvec3& p) {
  const glm::dvec3 n = axis - t * f.forward;
  return glm::dot(p - f.eye, n) / glm::length(n);
}

// fit_camera frames the sphere round the objects' box, 5 % larger: at any aspect that sphere
// touches the two sides of the narrower field of view and lies inside the other two, look_at is its centre, and the eye
// keeps its direction — a property of the frustum, checked without fit_camera's formula.
TEST(Oracle, FramingJustFitsTheBoundingSphereAtAnySize) {
  Rng r(7);
  for (const auto& [w, h] : {std::pair{480, 800}, std::pair{800, 480}, std::pair{300, 300},
                             std::pair{1920, 1080}, std::pair{200, 1000}}) {
    for (int trial = 0; trial < 5; ++trial) {
      SCOPED_TRACE(fmt::format("{}×{} trial {}", w, h, trial));
      Scene s;
      s.image.width = w, s.image.height = h;
      s.camera.fov_y_deg = r.uniform(20, 70);
      s.camera.eye = glm::dvec3(r.uniform(-3, 3), r.uniform(-1, 1), 4);
      s.camera.look_at = glm::dvec3(0.0);
      const glm::dvec3 direction = glm::normalize(s.camera.eye - s.camera.look_at);
      Object o = random_object(r, s);
      s.objects.push_back(o);
      // The box round the object's world-space vertices, placed as the oracle places them.
      glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
      const glm::dmat4 m = oracle::model_matrix(o.transform);
      const auto world = [&](const glm::vec3& p) { return glm::dvec3(m * glm::dvec4(glm::dvec3(p), 1)); };
      for (const glm::vec3& p : o.mesh.positions)
        lo = glm::min(lo, world(p)), hi = glm::max(hi, world(p));
      const glm::dvec3 centre = 0.5 * (lo + hi);
      const double radius = 0.5 * glm::length(hi - lo);
      fit_camera(s);
      EXPECT_LT(glm::length(s.camera.look_at - centre), 1e-9);
      EXPECT_LT(glm::length(glm::normalize(s.camera.eye - s.camera.look_at) - direction), 1e-9);
      const Frame f = frame_of(s.camera);
      const double ty = std::tan(s.camera.fov_y_deg * 3.14159265358979323846 / 360.0);
      const double tx = ty * double(w) / h;
      const bool portrait = tx < ty;
      for (const auto& [axis, t, narrow] :
           {std::tuple{f.right, tx, portrait}, std::tuple{-f.right, tx, portrait},
            std::tuple{f.up, ty, !portrait}, std::tuple{-f.up, ty, !portrait}}) {
        const double d = side_distance(f, axis, t, centre);
        // The sphere 5 % larger than the bounds' touches the narrower pair, and lies inside
        // the other.
        if (narrow)
          EXPECT_NEAR(d, -1.05 * radius, 1e-9 * radius);  // touching
        else
          EXPECT_LE(d, -1.05 * radius * (1 - 1e-12));     // inside
      }
    }
  }
}

// A model's light rig, in the camera's frame computed here: the key light above and to the left
// of the eye, the fill to the right and a little below, each as far from the eye as the eye is
// from what it looks at, the key brighter (docs/cli.md, MODEL).
TEST(Oracle, AModelsKeyLightIsAboveLeftAndItsFillRight) {
  test::TempDir dir;
  dir.write("box.off",
            "OFF\n8 6 0\n-1 -1 -1\n1 -1 -1\n1 1 -1\n-1 1 -1\n-1 -1 1\n1 -1 1\n1 1 1\n-1 1 1\n"
            "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 2 3 7 6\n4 1 2 6 5\n4 0 4 7 3\n");
  const Scene s = model_scene(dir / "box.off");
  ASSERT_EQ(s.lights.size(), 2u);
  const Frame f = frame_of(s.camera);
  const glm::dvec3 centre = s.camera.look_at;
  const double distance = glm::length(s.camera.eye - centre);
  const LightDesc &key = s.lights[0], &fill = s.lights[1];
  for (const LightDesc* l : {&key, &fill}) {
    EXPECT_FALSE(l->directional);
    EXPECT_NEAR(glm::length(l->position - centre), distance, 1e-9 * distance);
    EXPECT_GT(glm::dot(l->position - centre, -f.forward), 0.0);  // on the eye's side
  }
  // The key from the upper left, well to the side of the eye (−1.2, 1, 0.5 in right, up, back).
  EXPECT_NEAR(glm::dot(key.position - centre, f.up), distance / std::sqrt(2.69), 1e-9 * distance);
  EXPECT_NEAR(glm::dot(key.position - centre, f.right), -1.2 * distance / std::sqrt(2.69),
              1e-9 * distance);
  EXPECT_GT(glm::dot(fill.position - centre, f.right), 0.8 * distance);  // right
  EXPECT_LT(glm::dot(fill.position - centre, f.up), 0.0);                // a little below
  EXPECT_GT(key.intensity.x, 5 * fill.intensity.x);
}

}  // namespace
}  // namespace shadelab
