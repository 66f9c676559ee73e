// shadelab's own OFF reader, and what load_mesh does after it: checks, welding, degenerate faces.
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace shadelab;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    Mesh mesh = detail::read_off(text, "fuzz.off");
    check_mesh(mesh, "fuzz.off");
    weld_positions(mesh);
    remove_degenerate(mesh);
    check_mesh(mesh, "fuzz.off");
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), "fuzz.off");
  } catch (const std::exception& e) {
    fuzz::unexpected(e.what());
  }
  return 0;
}
