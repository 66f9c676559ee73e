// Helpers shared by the tests: scenes from TOML text, renders, the CLI run as a user runs it,
// and double-precision references to hold float results against.
#pragma once

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "shadelab/compare.h"
#include "shadelab/image.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"

namespace shadelab::test {

// The repository's root (for scenes/).
std::filesystem::path source_dir();

// A fresh, empty directory under the system's temporary directory, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  // Writes `text` to `name` in the directory; returns the path.
  std::filesystem::path write(const std::string& name, const std::string& text) const;

 private:
  std::filesystem::path path_;
};

SceneFile scene_from_toml(const std::string& toml, const std::filesystem::path& base = ".");
// The message of the InputError scene_from_toml(toml) throws, or "(no error)".
std::string parse_error(const std::string& toml);

// The ray-cast core's frame of `scene`, with `threads` threads.
Image render_raycast(const SceneFile& file, int threads = 0);

// Both cores on one prepared scene, compared as `shadelab compare` compares them.
struct CoreComparison {
  Frame raycast, scanline;
  Comparison metrics;
  // compare's default verdict: at most 0.01 % of pixels off by more than 1/255
  bool passes() const { return metrics.over_fraction * 100.0 <= 0.01; }
};
CoreComparison compare_cores(const SceneFile& file, Interp interp = Interp::Perspective);

// An object from a mesh built in the test.
Object object_from(Mesh mesh, NormalSource normals = NormalSource::Average, int material = -1);

struct CliResult {
  int exit_code;
  std::string out, err;
};
// The shadelab program the CLI tests run: the build's, or $SHADELAB_TEST_EXE (to hold another
// build — an installed one, an earlier commit's — to the same tests).
std::string shadelab_exe();

// Runs the shadelab binary with `args` (a shell-quoted string), after the shell text `prefix`
// ("ulimit -f 8;", "SHADELAB_FAULT=oom-write"). exit_code is 128 + N when signal N ended it.
CliResult run_cli(const std::string& args, const std::string& prefix = "");

// The InputError message load_mesh(path) gives, or "(no error)".
std::string mesh_error(const std::filesystem::path& path);

// A parameterised test's name from its description: every character but letters and digits
// becomes '_'.
std::string param_name(const std::string& description);

// The names in a directory, sorted.
std::vector<std::string> directory_listing(const std::filesystem::path& dir);

std::string read_bytes(const std::filesystem::path& path);

// Where the ray through pixel centre (px, py) meets the plane of triangle (a, b, c), in double:
// returns false when it misses the triangle. b1, b2 are the barycentrics of v1 and v2.
bool intersect_pixel(const CameraFrame& cam, double px, double py, const glm::dvec3& a,
                     const glm::dvec3& b, const glm::dvec3& c, double& b1, double& b2);

// A random input to the illumination model: a material (ns up to max_ns), a point and a
// directional light, a point in front of the eye and a unit normal.
struct ShadingCase {
  Material material;
  Lighting lighting;
  glm::vec3 P, N;
};
ShadingCase random_shading_case(std::mt19937& rng, float max_ns, SpecularModel specular);

// The illumination model in double precision: a second, independent transcription of
// docs/DESIGN.md.
glm::dvec3 reference_illuminate(const Material& m, const Lighting& l, const glm::dvec3& P,
                                const glm::dvec3& N);

// A unit quad in z = 0 as glTF 2 (u along x, v along y as glTF's v: down the image):
// positions, normals, texture coordinates and indices in one buffer, and a metallic-roughness
// material `pbr`. `image` (optional) is its base colour texture: a file name, or for a GLB
// (`binary`) the encoded image, stored in the binary chunk. Returns the file's bytes.
std::string gltf_quad(const nlohmann::json& pbr, const std::string& image, bool binary);

}  // namespace shadelab::test
