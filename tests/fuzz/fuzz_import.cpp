// Mesh import through the isolation: the input's first byte picks the format, the rest is the
// file, and load_mesh runs the importer process on it. Whatever Assimp does with the file, this
// process gets a mesh or a located InputError — a crash, a hang or an allocation storm in the
// importer included (its timeout lowered to 2 s here).
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz_util.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  ::setenv("SHADELAB_IMPORT_TIMEOUT", "2", 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace shadelab;
  if (size == 0) return 0;
  static const char* kExtensions[] = {".ply", ".obj", ".stl", ".gltf", ".glb", ".off"};
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() /
                   ("shadelab-fuzz-import-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  const std::filesystem::path path = dir / (std::string("m") + kExtensions[data[0] % 6]);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), std::streamsize(size - 1));
  }
  try {
    load_mesh(path);
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), path.string());
  } catch (const std::exception& e) {
    fuzz::unexpected(e.what());
  }
  std::filesystem::remove(path);
  return 0;
}
