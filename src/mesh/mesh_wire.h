// What the mesh importer process sends back over its pipe: a mesh, or the one-line error it
// would have thrown. The parent decodes it with every count checked against the bytes it got,
// so a truncated or corrupt reply is an error, never an out-of-bounds read or a huge allocation.
#pragma once

#include <string>
#include <string_view>

#include "shadelab/mesh.h"

namespace shadelab {

enum class ImportStatus : std::uint32_t {
  kOk = 0,
  kBadInput = 2,    // the file's fault: InputError
  kOutOfMemory = 3  // the importer hit its memory limit
};

std::string encode_import_reply(const Mesh& mesh);
std::string encode_import_error(ImportStatus status, std::string_view message);

// A decoded reply: the mesh (kOk), or the importer's one-line message (kBadInput; empty for
// kOutOfMemory, whose message the caller writes with the limit). decode_import_reply throws
// RunError("the mesh importer's reply is malformed (…)") when the bytes are not a whole reply.
struct ImportReply {
  ImportStatus status = ImportStatus::kOk;
  std::string message;  // for an error
  Mesh mesh;            // for kOk
};
ImportReply decode_import_reply(std::string_view bytes);

}  // namespace shadelab
