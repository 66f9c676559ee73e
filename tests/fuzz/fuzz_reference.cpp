// The reference core on scenes from text: a scene that parses, passes check_reference_scene and
// builds at most 2¹⁷ fine triangles (curves of one or two spans, spheres, planes, cubes) is
// rendered at 8×8 by the reference core — its tessellation, Newton's polish on tubes of any
// radius (zero and tiny ones included) and the shading of its exact hits. Every pixel must be
// finite.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "cores/reference.h"
#include "fuzz_util.h"
#include "shadelab/error.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace shadelab;
  static const std::filesystem::path base = [] {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("shadelab-fuzz-reference-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir;
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    SceneFile file = parse_scene(text, "fuzz.toml", base, SceneLimits{double(1 << 16), nullptr});
    Scene& scene = file.scene;
    if (reference_triangles(scene) > (1u << 17) || scene.objects.empty()) return 0;
    check_reference_scene(scene);
    scene.image.width = scene.image.height = 8;
    file.render.spp = 1;
    file.render.threads = 1;
    const PreparedScene ps = prepare(file);
    const Frame f =
        render_frame(ps, FrameOptions().with_core(Core::Reference).with_threads(1).with_scene(&scene));
    for (const glm::vec3& p : f.image.pixels)
      if (!std::isfinite(p.x + p.y + p.z)) fuzz::unexpected("a pixel that is not finite");
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), "fuzz.toml");
  } catch (const std::exception& e) {
    fuzz::unexpected(e.what());
  }
  return 0;
}
