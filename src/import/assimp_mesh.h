// The importer process's reader: a mesh file through Assimp, into shadelab's Mesh.
#pragma once

#include <filesystem>
#include <string>

#include "shadelab/mesh.h"

namespace shadelab {

// `text` is the file's contents (for the pre-checks), `ext` its lower-case extension, `name` the
// name messages use. Throws InputError.
Mesh read_with_assimp(const std::string& text, const std::string& ext,
                      const std::filesystem::path& path, const std::string& name);

}  // namespace shadelab
