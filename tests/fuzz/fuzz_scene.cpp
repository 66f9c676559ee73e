// The scene parser from text: the key-depth check, toml++, every key's checks, the shapes it
// generates (within a lowered budget, so that one input costs milliseconds).
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include "fuzz_util.h"
#include "shadelab/error.h"
#include "shadelab/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace shadelab;
  // Mesh paths resolve against an empty directory: the importer has its own target.
  static const std::filesystem::path base = [] {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("shadelab-fuzz-scene-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir;
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    parse_scene(text, "fuzz.toml", base, SceneLimits{double(1 << 16), nullptr});
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), "fuzz.toml");
  } catch (const std::exception& e) {
    fuzz::unexpected(e.what());
  }
  return 0;
}
