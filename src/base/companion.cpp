#include "base/companion.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "shadelab/error.h"

namespace shadelab {

std::string find_companion(const std::string& name, const std::string& what, const char* env,
                           const char* build_path, bool executable) {
  if (const char* e = std::getenv(env); e && *e) return e;
  const auto there = [&](const std::string& path) {
    return !path.empty() && ::access(path.c_str(), executable ? X_OK : R_OK) == 0;
  };
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string beside = ec ? "" : (self.parent_path() / name).string();
  if (there(beside)) return beside;
  // An installed program: PREFIX/bin/shadelab, its companions in PREFIX/libexec/shadelab.
  const std::string installed =
      ec ? "" : (self.parent_path().parent_path() / "libexec" / "shadelab" / name).string();
  if (there(installed)) return installed;
  // The library inside another program (the Python module, PREFIX/lib/python3/dist-packages):
  // beside the shared object it is linked into, or in PREFIX/libexec/shadelab from there.
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&find_companion), &info) && info.dli_fname &&
      *info.dli_fname) {
    const auto object = std::filesystem::absolute(info.dli_fname, ec);
    if (!ec && object != self) {
      const auto dir = object.parent_path();
      if (there((dir / name).string())) return (dir / name).string();
      const auto prefix = dir.parent_path().parent_path().parent_path();
      const std::string libexec = (prefix / "libexec" / "shadelab" / name).string();
      if (there(libexec)) return libexec;
    }
  }
  if (build_path && there(build_path)) return build_path;
  throw RunError(fmt::format("the {} '{}' is missing (looked for {})", what, name,
                             beside.empty() ? "it beside shadelab" : beside));
}

}  // namespace shadelab
