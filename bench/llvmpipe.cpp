#define GL_GLEXT_PROTOTYPES
#include "llvmpipe.h"

#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <tuple>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "base/stats.h"
#include "base/stopwatch.h"

namespace shadelab::bench {

namespace {

const char* kVertexShader = R"(#version 120
varying vec3 position;   // camera-relative, as shadelab shades
varying vec3 normal;
void main() {
  position = gl_Vertex.xyz;
  normal = gl_Normal;
  gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
)";

// shadelab's model: ka·Ia + Σ f·I·(kd·max(N·L,0) + [N·L>0]·ks·max(R·V,0)^ns), two-sided.
const char* kFragmentShader = R"(#version 120
varying vec3 position;
varying vec3 normal;
uniform vec3 ka, kd, ks, ambient;
uniform float ns;
uniform int light_count;
uniform vec4 light_position[4];   // w = 0: a direction towards the light
uniform vec3 light_intensity[4], light_attenuation[4];
void main() {
  vec3 N = normalize(normal);
  vec3 V = normalize(-position);
  if (!gl_FrontFacing) N = -N;
  vec3 I = ka * ambient;
  for (int l = 0; l < light_count; ++l) {
    vec3 L;
    float f = 1.0;
    if (light_position[l].w == 0.0) {
      L = light_position[l].xyz;
    } else {
      vec3 d = light_position[l].xyz - position;
      float dist = length(d);
      L = d / dist;
      vec3 c = light_attenuation[l];
      f = min(1.0, 1.0 / (c.x + c.y * dist + c.z * dist * dist));
    }
    float ndotl = dot(N, L);
    if (ndotl > 0.0) {
      vec3 R = 2.0 * ndotl * N - L;
      I += f * light_intensity[l] * (kd * ndotl + ks * pow(max(dot(R, V), 0.0), ns));
    }
  }
  gl_FragColor = vec4(I, 1.0);
}
)";

GLuint compile(GLenum type, const char* source) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("llvmpipe: shader: ") + log);
  }
  return s;
}

}  // namespace

struct Llvmpipe::Impl {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> buffer;
  int width, height;
  ShadingMode mode;
  GLuint vbo = 0, ibo = 0, program = 0;
  struct Range {
    std::uint32_t material, first, count;
  };
  std::vector<Range> ranges;
  const PreparedScene* ps;
};

void Llvmpipe::set_threads(int threads) {
  setenv("LP_NUM_THREADS", std::to_string(threads).c_str(), 1);
}

Llvmpipe::Llvmpipe(const PreparedScene& ps, ShadingMode mode, int width, int height)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.width = width, m.height = height, m.mode = mode, m.ps = &ps;
  if (ps.cache.corner_normal.empty())
    throw std::runtime_error("llvmpipe: the scene must be prepared with normals");
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_PROFILE,
                         OSMESA_COMPAT_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         2,
                         0};
  m.context = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!m.context) throw std::runtime_error("llvmpipe: no OSMesa context");
  m.buffer.resize(std::size_t(width) * height * 4);
  if (!OSMesaMakeCurrent(m.context, m.buffer.data(), GL_UNSIGNED_BYTE, width, height))
    throw std::runtime_error("llvmpipe: OSMesaMakeCurrent failed");
  OSMesaPixelStore(OSMESA_Y_UP, 0);

  const Stopwatch first;
  // One GL vertex per distinct (position, normal) pair; triangles sorted by material.
  using Key = std::tuple<std::uint32_t, float, float, float>;
  std::map<Key, std::uint32_t> ids;
  std::vector<float> vertices;
  std::vector<std::vector<std::uint32_t>> by_material(ps.materials.size());
  for (std::size_t t = 0; t < ps.triangles.size(); ++t)
    for (int j = 0; j < 3; ++j) {
      const glm::vec3 n = ps.cache.corner_normal[3 * t + j];
      const Key key{ps.triangles[t][j], n.x, n.y, n.z};
      auto [it, added] = ids.try_emplace(key, std::uint32_t(vertices.size() / 6));
      if (added) {
        const glm::vec3 p = ps.positions[ps.triangles[t][j]];
        vertices.insert(vertices.end(), {p.x, p.y, p.z, n.x, n.y, n.z});
      }
      by_material[ps.material_of[t]].push_back(it->second);
    }
  std::vector<std::uint32_t> indices;
  for (std::uint32_t mat = 0; mat < by_material.size(); ++mat) {
    if (by_material[mat].empty()) continue;
    m.ranges.push_back(
        {mat, std::uint32_t(indices.size()), std::uint32_t(by_material[mat].size())});
    indices.insert(indices.end(), by_material[mat].begin(), by_material[mat].end());
  }
  glGenBuffers(1, &m.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(float)), vertices.data(),
               GL_STATIC_DRAW);
  glGenBuffers(1, &m.ibo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(indices.size() * sizeof(std::uint32_t)),
               indices.data(), GL_STATIC_DRAW);
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  glVertexPointer(3, GL_FLOAT, 6 * sizeof(float), nullptr);
  glNormalPointer(GL_FLOAT, 6 * sizeof(float), reinterpret_cast<const void*>(3 * sizeof(float)));

  // The camera: shadelab's frame, eye at the origin; near and far round the scene's depths. (A
  // 24-bit depth buffer between shadelab's near, 10⁻⁵ of the scene, and a far of 10⁴ resolves
  // nothing: at depth 2 its step is ~15 units, and GL drew the bunny's far side over its near
  // side in places.)
  const CameraFrame& c = ps.camera;
  double lo = HUGE_VAL, hi = 0;
  for (const glm::vec3& p : ps.positions) {
    const double z = glm::dot(glm::dvec3(p), glm::dvec3(c.forward));
    if (z > 0) lo = std::min(lo, z), hi = std::max(hi, z);
  }
  const double near = lo < HUGE_VAL ? std::max(double(c.near), 0.5 * lo) : double(c.near);
  const double far = hi > 0 ? 2 * hi : 1e4;
  glViewport(0, 0, width, height);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  const double top = near * c.tan_half_fov, right = top * c.aspect;
  glFrustum(-right, right, -top, top, near, far);
  glMatrixMode(GL_MODELVIEW);
  const GLfloat view[16] = {c.right.x,
                            c.up.x,
                            -c.forward.x,
                            0,
                            c.right.y,
                            c.up.y,
                            -c.forward.y,
                            0,
                            c.right.z,
                            c.up.z,
                            -c.forward.z,
                            0,
                            0,
                            0,
                            0,
                            1};
  glLoadMatrixf(view);
  glEnable(GL_DEPTH_TEST);
  glClearColor(ps.background.x, ps.background.y, ps.background.z, 1.f);

  const Lighting& lighting = ps.lighting;
  if (mode == ShadingMode::Phong) {
    m.program = glCreateProgram();
    glAttachShader(m.program, compile(GL_VERTEX_SHADER, kVertexShader));
    glAttachShader(m.program, compile(GL_FRAGMENT_SHADER, kFragmentShader));
    glLinkProgram(m.program);
    GLint ok = 0;
    glGetProgramiv(m.program, GL_LINK_STATUS, &ok);
    if (!ok) throw std::runtime_error("llvmpipe: the Phong program does not link");
    glUseProgram(m.program);
    const int n = std::min<int>(4, int(lighting.lights.size()));
    glUniform1i(glGetUniformLocation(m.program, "light_count"), n);
    glUniform3fv(glGetUniformLocation(m.program, "ambient"), 1, &lighting.ambient.x);
    for (int l = 0; l < n; ++l) {
      const Light& li = lighting.lights[l];
      const glm::vec4 p =
          li.directional ? glm::vec4(li.to_light, 0.f) : glm::vec4(li.position, 1.f);
      glUniform4fv(glGetUniformLocation(m.program, fmt::format("light_position[{}]", l).c_str()), 1,
                   &p.x);
      glUniform3fv(glGetUniformLocation(m.program, fmt::format("light_intensity[{}]", l).c_str()),
                   1, &li.intensity.x);
      glUniform3fv(glGetUniformLocation(m.program, fmt::format("light_attenuation[{}]", l).c_str()),
                   1, &li.attenuation.x);
    }
  } else {
    glShadeModel(GL_SMOOTH);
    glEnable(GL_LIGHTING);
    glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, GL_TRUE);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, lighting.two_sided ? GL_TRUE : GL_FALSE);
    const GLfloat ambient[4] = {lighting.ambient.x, lighting.ambient.y, lighting.ambient.z, 1.f};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, ambient);
    for (std::size_t l = 0; l < lighting.lights.size() && l < 8; ++l) {
      const Light& li = lighting.lights[l];
      const GLenum id = GLenum(GL_LIGHT0 + l);
      glEnable(id);
      const glm::vec4 p =
          li.directional ? glm::vec4(li.to_light, 0.f) : glm::vec4(li.position, 1.f);
      glLightfv(id, GL_POSITION, &p.x);  // the modelview is the view: positions are camera-relative
      const GLfloat colour[4] = {li.intensity.x, li.intensity.y, li.intensity.z, 1.f};
      const GLfloat none[4] = {0, 0, 0, 1};
      glLightfv(id, GL_AMBIENT, none);
      glLightfv(id, GL_DIFFUSE, colour);
      glLightfv(id, GL_SPECULAR, colour);
      glLightf(id, GL_CONSTANT_ATTENUATION, li.attenuation.x);
      glLightf(id, GL_LINEAR_ATTENUATION, li.attenuation.y);
      glLightf(id, GL_QUADRATIC_ATTENUATION, li.attenuation.z);
    }
  }
  draw();
  first_frame_seconds_ = first.seconds();
}

Llvmpipe::~Llvmpipe() {
  if (impl_->context) OSMesaDestroyContext(impl_->context);
}

void Llvmpipe::draw() {
  Impl& m = *impl_;
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  for (const Impl::Range& r : m.ranges) {
    const Material& mat = m.ps->materials[r.material];
    if (m.mode == ShadingMode::Phong) {
      glUniform3fv(glGetUniformLocation(m.program, "ka"), 1, &mat.ka.x);
      glUniform3fv(glGetUniformLocation(m.program, "kd"), 1, &mat.kd.x);
      glUniform3fv(glGetUniformLocation(m.program, "ks"), 1, &mat.ks.x);
      glUniform1f(glGetUniformLocation(m.program, "ns"), mat.ns);
    } else {
      const GLfloat ka[4] = {mat.ka.x, mat.ka.y, mat.ka.z, 1},
                    kd[4] = {mat.kd.x, mat.kd.y, mat.kd.z, 1},
                    ks[4] = {mat.ks.x, mat.ks.y, mat.ks.z, 1};
      glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT, ka);
      glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, kd);
      glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, ks);
      glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, std::min(128.f, mat.ns));  // GL's limit
    }
    glDrawElements(GL_TRIANGLES, GLsizei(r.count), GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(std::size_t(r.first) * sizeof(std::uint32_t)));
  }
  glFinish();
}

glm::vec3 Llvmpipe::pixel(int x, int y) const {
  const unsigned char* p = &impl_->buffer[(std::size_t(y) * impl_->width + x) * 4];
  return glm::vec3(p[0], p[1], p[2]) / 255.f;
}

}  // namespace shadelab::bench
