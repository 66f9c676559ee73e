// shadelab's own OBJ and MTL readers on the same input, and what load_mesh does after the OBJ
// reader: checks, welding, degenerate faces. The OBJ's material libraries are looked for in a
// directory that does not exist (each a warning); the MTL reader gets the input itself.
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace shadelab;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    Mesh mesh = detail::read_obj(text, "fuzz.obj", "/nonexistent-shadelab-fuzz");
    check_mesh(mesh, "fuzz.obj");
    weld_positions(mesh);
    remove_degenerate(mesh);
    check_mesh(mesh, "fuzz.obj");
    for (const std::string& w : mesh.warnings) fuzz::expect_located_message(w, "fuzz.obj");
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), "fuzz.obj");
  } catch (const std::exception& e) {
    fuzz::unexpected(e.what());
  }
  try {
    const detail::ObjMaterials m = detail::read_mtl(text, "fuzz.mtl", "/nonexistent-shadelab-fuzz");
    for (const std::string& w : m.warnings) fuzz::expect_located_message(w, "fuzz.mtl");
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), "fuzz.mtl");
  } catch (const std::exception& e) {
    fuzz::unexpected(e.what());
  }
  return 0;
}
