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
uniform int shadow_light;          // the light whose shadow map is bound, or -1
uniform samplerCube shadow_map;    // its distances from the light, per direction
uniform float shadow_texel;        // a texel's angle: 2 / the map's size
// Whether the point is lit by the shadowing light: its distance, less a bias of a texel's width
// there (times 1 + tan θ, at most 10 texels), no more than the nearest distance the map holds.
bool lit(vec3 to_light, vec3 N) {
  float d = length(to_light);
  float c = max(abs(dot(N, to_light)) / d, 0.1);
  float bias = d * shadow_texel * (1.0 + sqrt(1.0 - c * c) / c);
  return d - bias <= textureCube(shadow_map, -to_light).r;
}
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
    if (ndotl > 0.0 && (l != shadow_light || lit(light_position[l].xyz - position, N))) {
      vec3 R = 2.0 * ndotl * N - L;
      I += f * light_intensity[l] * (kd * ndotl + ks * pow(max(dot(R, V), 0.0), ns));
    }
  }
  gl_FragColor = vec4(I, 1.0);
}
)";

// The shadow map's pass: each fragment's distance from the light (camera-relative positions).
const char* kDistanceVertexShader = R"(#version 120
varying vec3 position;
void main() {
  position = gl_Vertex.xyz;
  gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
)";
const char* kDistanceFragmentShader = R"(#version 120
varying vec3 position;
uniform vec3 light;
void main() { gl_FragColor = vec4(length(position - light), 0.0, 0.0, 1.0); }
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

GLuint link(const char* vertex, const char* fragment, const char* what) {
  const GLuint program = glCreateProgram();
  glAttachShader(program, compile(GL_VERTEX_SHADER, vertex));
  glAttachShader(program, compile(GL_FRAGMENT_SHADER, fragment));
  glLinkProgram(program);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) throw std::runtime_error(std::string("llvmpipe: the ") + what + " program does not link");
  return program;
}

// A view matrix (column-major) looking from `eye` along `forward` with `up`, as gluLookAt's.
void look_along(const glm::vec3& eye, const glm::vec3& forward, const glm::vec3& up, GLfloat m[16]) {
  const glm::vec3 f = glm::normalize(forward), r = glm::normalize(glm::cross(f, up)),
                  u = glm::cross(r, f);
  const GLfloat v[16] = {r.x, u.x, -f.x, 0, r.y, u.y, -f.y, 0, r.z, u.z, -f.z, 0,
                         -glm::dot(r, eye), -glm::dot(u, eye), glm::dot(f, eye), 1};
  std::copy(v, v + 16, m);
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
  // The shadow map: a cube of distances round the first shadowing light, rendered every frame.
  int shadow_size = 0;
  glm::vec3 shadow_light{0.f};
  double shadow_near = 0, shadow_far = 0;
  GLuint cube = 0, fbo = 0, depth = 0, distance_program = 0;
  GLfloat view[16];
  double near, far;
  void draw_shadow_map() const;
};

void Llvmpipe::set_threads(int threads) {
  setenv("LP_NUM_THREADS", std::to_string(threads).c_str(), 1);
}

Llvmpipe::Llvmpipe(const PreparedScene& ps, ShadingMode mode, int width, int height,
                   int shadow_map)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.width = width, m.height = height, m.mode = mode, m.ps = &ps;
  if (shadow_map > 0 && mode != ShadingMode::Phong)
    throw std::runtime_error("llvmpipe: shadows are drawn in Phong (GLSL) only");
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
  std::copy(view, view + 16, m.view);
  m.near = near, m.far = far;
  glEnable(GL_DEPTH_TEST);
  glClearColor(ps.background.x, ps.background.y, ps.background.z, 1.f);

  const Lighting& lighting = ps.lighting;
  if (mode == ShadingMode::Phong) {
    m.program = link(kVertexShader, kFragmentShader, "Phong");
    glUseProgram(m.program);
    glUniform1i(glGetUniformLocation(m.program, "shadow_light"), -1);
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
  if (shadow_map > 0) {
    int l = 0;
    while (l < int(lighting.lights.size()) && !lighting.lights[std::size_t(l)].shadows) ++l;
    if (l == int(lighting.lights.size()) || l >= 4 || lighting.lights[std::size_t(l)].directional)
      throw std::runtime_error("llvmpipe: shadows need a point light among the first four that casts them");
    m.shadow_size = shadow_map;
    m.shadow_light = lighting.lights[std::size_t(l)].position;
    // The light's near and far round the scene's distances from it (a 24-bit depth buffer).
    double lo = HUGE_VAL, hi = 0;
    for (const glm::vec3& p : ps.positions) {
      const double d = glm::length(glm::dvec3(p) - glm::dvec3(m.shadow_light));
      lo = std::min(lo, d), hi = std::max(hi, d);
    }
    m.shadow_near = std::max(1e-4 * hi, 0.5 * lo / std::sqrt(3.0)), m.shadow_far = 2 * hi;
    glGenTextures(1, &m.cube);
    glBindTexture(GL_TEXTURE_CUBE_MAP, m.cube);
    for (int f = 0; f < 6; ++f)
      glTexImage2D(GLenum(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f), 0, GL_R32F, shadow_map, shadow_map, 0,
                   GL_RED, GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glGenRenderbuffers(1, &m.depth);
    glBindRenderbuffer(GL_RENDERBUFFER, m.depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, shadow_map, shadow_map);
    glGenFramebuffers(1, &m.fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m.depth);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_CUBE_MAP_POSITIVE_X,
                           m.cube, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("llvmpipe: the shadow map's framebuffer is not complete");
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    m.distance_program = link(kDistanceVertexShader, kDistanceFragmentShader, "distance");
    glUseProgram(m.distance_program);
    glUniform3fv(glGetUniformLocation(m.distance_program, "light"), 1, &m.shadow_light.x);
    glUseProgram(m.program);
    glUniform1i(glGetUniformLocation(m.program, "shadow_light"), l);
    glUniform1i(glGetUniformLocation(m.program, "shadow_map"), 0);
    glUniform1f(glGetUniformLocation(m.program, "shadow_texel"), 2.f / float(shadow_map));
  }
  draw();
  first_frame_seconds_ = first.seconds();
}

void Llvmpipe::Impl::draw_shadow_map() const {
  // GL's cube faces: +x −x +y −y +z −z, each seen with its conventional up.
  const glm::vec3 forward[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const glm::vec3 up[6] = {{0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, -1, 0}, {0, -1, 0}};
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, shadow_size, shadow_size);
  glMatrixMode(GL_PROJECTION);
  glPushMatrix();
  glLoadIdentity();
  glFrustum(-shadow_near, shadow_near, -shadow_near, shadow_near, shadow_near, shadow_far);
  glMatrixMode(GL_MODELVIEW);
  glPushMatrix();
  glUseProgram(distance_program);
  glClearColor(float(HUGE_VAL), 0.f, 0.f, 1.f);
  for (int f = 0; f < 6; ++f) {
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0,
                           GLenum(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f), cube, 0);
    GLfloat face[16];
    look_along(shadow_light, forward[f], up[f], face);
    glLoadMatrixf(face);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    for (const Range& r : ranges)
      glDrawElements(GL_TRIANGLES, GLsizei(r.count), GL_UNSIGNED_INT,
                     reinterpret_cast<const void*>(std::size_t(r.first) * sizeof(std::uint32_t)));
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glMatrixMode(GL_PROJECTION);
  glPopMatrix();
  glMatrixMode(GL_MODELVIEW);
  glPopMatrix();
  glViewport(0, 0, width, height);
  glClearColor(ps->background.x, ps->background.y, ps->background.z, 1.f);
  glUseProgram(program);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_CUBE_MAP, cube);
}

Llvmpipe::~Llvmpipe() {
  if (impl_->context) OSMesaDestroyContext(impl_->context);
}

void Llvmpipe::draw() {
  Impl& m = *impl_;
  if (m.shadow_size > 0) m.draw_shadow_map();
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
