#include "util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "cores/embree_isa.h"
#include "cores/raycast.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"

namespace shadelab::test {

std::filesystem::path source_dir() {
  return SHADELAB_SOURCE_DIR;
}

TempDir::TempDir() {
  static int counter = 0;
  path_ = std::filesystem::temp_directory_path() /
          fmt::format("shadelab-test-{}-{}-{}", ::getpid(), counter++, std::random_device{}());
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::filesystem::path TempDir::write(const std::string& name, const std::string& text) const {
  const auto p = path_ / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

SceneFile scene_from_toml(const std::string& toml, const std::filesystem::path& base) {
  return parse_scene(toml, "test.toml", base);
}

std::string parse_error(const std::string& toml) {
  try {
    scene_from_toml(toml);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

Image render_raycast(const SceneFile& file, int threads) {
  const PreparedScene ps = prepare(file);
  return render_frame(ps, FrameOptions().with_threads(threads)).image;
}

CoreComparison compare_cores(const SceneFile& file, Interp interp) {
  const PreparedScene ps = prepare(file);
  CoreComparison c;
  const FrameOptions options = FrameOptions().with_interp(interp).with_prims(true);
  c.raycast = render_frame(ps, FrameOptions(options).with_core(Core::Raycast));
  c.scanline = render_frame(ps, FrameOptions(options).with_core(Core::Scanline));
  c.metrics = compare_images(c.raycast.image, c.scanline.image, 1.0 / 255.0, c.raycast.prims,
                             c.scanline.prims);
  return c;
}

Object object_from(Mesh mesh, NormalSource normals, int material) {
  Object o;
  o.label = "test mesh";
  if (mesh.polygons.empty())
    for (std::uint32_t i = 0; i < mesh.triangles.size(); ++i) mesh.polygons.push_back(i);
  o.mesh = std::move(mesh);
  o.normals = normals;
  o.material = material;
  return o;
}

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string shadelab_exe() {
  const char* other = std::getenv("SHADELAB_TEST_EXE");
  return other && *other ? other : SHADELAB_EXE;
}

CliResult run_cli(const std::string& args, const std::string& prefix) {
  TempDir dir;
  const auto out = dir / "stdout", err = dir / "stderr";
  // exec: the shell's status is the program's own, 128 + N when a signal ended it.
  const std::string cmd = fmt::format("{} exec {} {} >{} 2>{} </dev/null", prefix, shadelab_exe(),
                                      args, out.string(), err.string());
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status)     ? WEXITSTATUS(status)
                   : WIFSIGNALED(status) ? 128 + WTERMSIG(status)
                                         : -1;
  return {code, read_bytes(out), read_bytes(err)};
}

std::string mesh_error(const std::filesystem::path& path) {
  try {
    load_mesh(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string param_name(const std::string& description) {
  std::string name = description;
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
}

std::vector<std::string> directory_listing(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

bool intersect_pixel(const CameraFrame& cam, double px, double py, const glm::dvec3& a,
                     const glm::dvec3& b, const glm::dvec3& c, double& b1, double& b2) {
  const double nx = 2.0 * px / cam.width - 1.0, ny = 1.0 - 2.0 * py / cam.height;
  const glm::dvec3 d = glm::dvec3(cam.forward) +
                       glm::dvec3(cam.right) * (nx * cam.tan_half_fov * cam.aspect) +
                       glm::dvec3(cam.up) * (ny * cam.tan_half_fov);
  // Möller–Trumbore in double, origin at the eye (the origin).
  const glm::dvec3 e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
  const double det = glm::dot(e1, p);
  if (std::abs(det) < 1e-300) return false;
  const glm::dvec3 s = -a;
  b1 = glm::dot(s, p) / det;
  const glm::dvec3 q = glm::cross(s, e1);
  b2 = glm::dot(d, q) / det;
  const double t = glm::dot(e2, q) / det;
  return t > 0 && b1 >= 0 && b2 >= 0 && b1 + b2 <= 1;
}

ShadingCase random_shading_case(std::mt19937& rng, float max_ns, SpecularModel specular) {
  std::uniform_real_distribution<float> u(-1.f, 1.f), pos(0.f, 1.f);
  ShadingCase c;
  c.material = {{pos(rng), pos(rng), pos(rng)},
                {pos(rng), pos(rng), pos(rng)},
                {pos(rng), pos(rng), pos(rng)},
                max_ns * pos(rng)};
  c.lighting.specular = specular;
  c.lighting.lights = {
      // c0 from 0.05: near the light 1/(c0 + c1·d + c2·d²) exceeds 1, and the model's min(1, …)
      // clamps it (for about a third of the cases).
      Light{false, glm::vec3(u(rng), u(rng), u(rng)) * 5.f, {}, glm::vec3(1.f),
            {0.05f + 1.2f * pos(rng), 0.3f * pos(rng), 0.05f * pos(rng)}},
      Light{
          true, {}, glm::normalize(glm::vec3(u(rng), u(rng), u(rng))), glm::vec3(0.5f), {1, 0, 0}}};
  c.P = glm::vec3(u(rng), u(rng), -2.f + u(rng));
  c.N = glm::normalize(glm::vec3(u(rng), u(rng), u(rng)));
  return c;
}

glm::dvec3 reference_illuminate(const Material& m, const Lighting& l, const glm::dvec3& P,
                                const glm::dvec3& N) {
  glm::dvec3 I = glm::dvec3(m.ka) * glm::dvec3(l.ambient);
  const glm::dvec3 V = -glm::normalize(P);
  for (const Light& light : l.lights) {
    glm::dvec3 L;
    double f = 1.0;
    if (light.directional) {
      L = glm::dvec3(light.to_light);
    } else {
      const glm::dvec3 d = glm::dvec3(light.position) - P;
      const double dist = glm::length(d);
      L = d / dist;
      const glm::dvec3 c(light.attenuation);
      f = std::min(1.0, 1.0 / (c.x + c.y * dist + c.z * dist * dist));
    }
    const double ndl = glm::dot(N, L);
    const double diffuse = std::max(ndl, 0.0);
    double spec = 0.0;
    if (ndl > 0) {
      const double cosine = l.specular == SpecularModel::Phong ? glm::dot(2.0 * ndl * N - L, V)
                                                               : glm::dot(N, glm::normalize(L + V));
      spec = std::pow(std::max(cosine, 0.0), double(m.ns));
    }
    I += f * glm::dvec3(light.intensity) * (glm::dvec3(m.kd) * diffuse + glm::dvec3(m.ks) * spec);
  }
  return I;
}

// (util.h) positions, normals, texture coordinates (glTF's: v down,
// (0, 0) the image's top left) and indices in one buffer, and a metallic-roughness material.
// `image` (optional) is the base colour texture's: a file name, or for a GLB (`binary`) the
// encoded image, stored in the binary chunk. Returns the file's bytes.
std::string gltf_quad(const nlohmann::json& pbr, const std::string& image, bool binary) {
  std::string bin;
  const auto put = [&](const auto& values) {
    for (auto v : values) bin.append(reinterpret_cast<const char*>(&v), sizeof v);
  };
  put(std::vector<float>{-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0});  // 48 bytes at 0
  put(std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1});      // 48 at 48
  put(std::vector<float>{0, 1, 1, 1, 1, 0, 0, 0});                  // 32 at 96
  put(std::vector<std::uint16_t>{0, 1, 2, 0, 2, 3});                // 12 at 128
  const std::size_t geometry = bin.size();
  if (binary && !image.empty()) bin += image;
  while (bin.size() % 4) bin += '\0';
  nlohmann::json material = {{"pbrMetallicRoughness", pbr}};
  nlohmann::json j = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}}}},
      {"meshes",
       {{{"primitives",
          {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}}},
            {"indices", 3},
            {"material", 0}}}}}}},
      {"materials", {material}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
        {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 48}},
        {{"buffer", 0}, {"byteOffset", 96}, {"byteLength", 32}},
        {{"buffer", 0}, {"byteOffset", 128}, {"byteLength", 12}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 4},
         {"type", "VEC3"},
         {"min", {-1, -1, 0}},
         {"max", {1, 1, 0}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
        {{"bufferView", 2}, {"componentType", 5126}, {"count", 4}, {"type", "VEC2"}},
        {{"bufferView", 3}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}}}}};
  if (!image.empty()) {
    j["textures"] = {{{"source", 0}}};
    j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
    if (binary) {
      j["bufferViews"].push_back(
          {{"buffer", 0}, {"byteOffset", geometry}, {"byteLength", image.size()}});
      j["images"] = {{{"bufferView", 4}, {"mimeType", "image/png"}}};
    } else {
      j["images"] = {{{"uri", image}}};
    }
  }
  if (!binary) {
    static const char* const kBase64 =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string b64;
    for (std::size_t i = 0; i < bin.size(); i += 3) {
      const std::uint32_t n = std::uint32_t(std::uint8_t(bin[i])) << 16 |
                              std::uint32_t(i + 1 < bin.size() ? std::uint8_t(bin[i + 1]) : 0)
                                  << 8 |
                              std::uint32_t(i + 2 < bin.size() ? std::uint8_t(bin[i + 2]) : 0);
      b64 += kBase64[n >> 18], b64 += kBase64[n >> 12 & 63];
      b64 += i + 1 < bin.size() ? kBase64[n >> 6 & 63] : '=';
      b64 += i + 2 < bin.size() ? kBase64[n & 63] : '=';
    }
    j["buffers"] = {
        {{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + b64}}};
    return j.dump();
  }
  j["buffers"] = {{{"byteLength", bin.size()}}};
  std::string text = j.dump();
  while (text.size() % 4) text += ' ';
  std::string glb;
  const auto u32 = [&](std::uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
  glb += "glTF";
  u32(2);
  u32(std::uint32_t(12 + 8 + text.size() + 8 + bin.size()));
  u32(std::uint32_t(text.size()));
  u32(0x4E4F534A);  // JSON
  glb += text;
  u32(std::uint32_t(bin.size()));
  u32(0x004E4942);  // BIN
  glb += bin;
  return glb;
}

}  // namespace shadelab::test

namespace shadelab::test {
namespace {

// Under SHADELAB_EMBREE_CONFIG naming kernels this CPU cannot run (the suite's isa=avx512 run
// on an AVX2 machine: tests/CMakeLists.txt), the test program says why and exits 77, which ctest
// counts as skipped (SKIP_RETURN_CODE), rather than failing on the refusal or dying of an
// illegal instruction. (gtest's own skip from an environment is reported as a pass.)
class KernelsThisCpuRuns : public ::testing::Environment {
 public:
  static constexpr int kSkipped = 77;
  void SetUp() override {
    try {
      embree_user_config();
    } catch (const InputError& e) {
      const std::string why = e.what();
      if (why.find("cannot run it") == std::string::npos) return;
      std::fprintf(stdout, "skipped: %s\n", why.c_str());
      std::fflush(stdout);
      std::_Exit(kSkipped);
    }
  }
};

const auto* const kKernels = ::testing::AddGlobalTestEnvironment(new KernelsThisCpuRuns);

}  // namespace
}  // namespace shadelab::test
