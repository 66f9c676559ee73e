// Files that ship beside the shadelab executable: the mesh importer process (load_mesh.cpp) and
// the image I/O module (image.cpp).
#pragma once

#include <string>

namespace shadelab {

// Where companion `name` (a `what`: "mesh importer", "image module") is: the value of
// environment variable `env` when set and not empty; else `name` in the directory of the
// running executable (/proc/self/exe), if there; else in ../libexec/shadelab from it (where
// `cmake --install` puts them), if there; else `build_path` (the build tree's copy, for
// programs in its subdirectories: tests, bench, fuzz targets; may be null), if there. "There"
// means executable when `executable`, else readable. Throws RunError naming where it looked.
std::string find_companion(const std::string& name, const std::string& what, const char* env,
                           const char* build_path, bool executable);

}  // namespace shadelab
