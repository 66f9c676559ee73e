// Files that ship beside the shadelab executable: the mesh importer process (load_mesh.cpp) and
// the image I/O module (image.cpp).
#pragma once

#include <string>

namespace shadelab {

// Where companion `name` (a `what`: "mesh importer", "image module") is: the value of
// environment variable `env` when set and not empty; else `name` in the directory of the
// running executable (/proc/self/exe), if there; else in ../libexec/shadelab from it (where
// `cmake --install` puts them), if there; else, for the library inside another program's shared
// object (the Python module), beside that object or in PREFIX/libexec/shadelab from its
// PREFIX/lib/python3/dist-packages; else `build_path` (the build tree's copy, for programs in
// its subdirectories: tests, bench, fuzz targets; may be null), if there. "There" means
// executable when `executable`, else readable. Throws RunError naming where it looked.
std::string find_companion(const std::string& name, const std::string& what, const char* env,
                           const char* build_path, bool executable);

}  // namespace shadelab
