// The importer's reply as the parent decodes it: a truncated or corrupt reply is a RunError,
// never an out-of-bounds read or an allocation beyond the bytes received.
#include <cstdint>
#include <string_view>

#include "fuzz_util.h"
#include "mesh/mesh_wire.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace shadelab;
  try {
    ImportReply reply =
        decode_import_reply(std::string_view(reinterpret_cast<const char*>(data), size));
    if (reply.status == ImportStatus::kOk) {
      check_mesh(reply.mesh, "reply");
      weld_positions(reply.mesh);
      remove_degenerate(reply.mesh);
    }
  } catch (const RunError& e) {
    fuzz::expect_located_message(e.what(), "the mesh importer's reply is malformed");
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), "reply");
  } catch (const std::exception& e) {
    fuzz::unexpected(e.what());
  }
  return 0;
}
