// shadelab-import: reads one mesh file through Assimp and writes it to standard output in the
// form mesh_wire.h describes. shadelab runs it as a child process under limits (load_mesh.cpp),
// so that whatever a file does to Assimp — a crash, an endless loop, an allocation storm — ends
// this process and becomes a located error in shadelab.
//
//   shadelab-import FILE NAME MEMORY_BYTES CPU_SECONDS
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <new>
#include <string>

#include <fmt/format.h>

#include "assimp_mesh.h"
#include "base/input.h"
#include "mesh/mesh_wire.h"
#include "shadelab/error.h"

namespace {

void limit(int resource, rlim_t value) {
  const rlimit r{value, value};
  ::setrlimit(resource, &r);
}

bool write_all(const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(STDOUT_FILENO, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += std::size_t(n);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace shadelab;
  if (argc != 5) {
    fmt::print(stderr, "usage: shadelab-import FILE NAME MEMORY_BYTES CPU_SECONDS\n");
    return 64;
  }
  const std::string path = argv[1], name = argv[2];
  const unsigned long long memory = std::strtoull(argv[3], nullptr, 10);
  const unsigned long long cpu = std::strtoull(argv[4], nullptr, 10);
  limit(RLIMIT_CORE, 0);   // a crash leaves no core file behind
  limit(RLIMIT_FSIZE, 0);  // an importer writes no files
  if (cpu) limit(RLIMIT_CPU, rlim_t(cpu));
#if !defined(__SANITIZE_ADDRESS__)
  // (AddressSanitizer reserves terabytes of address space; the parent's watch on the resident
  // size bounds a sanitized importer instead.)
  if (memory) limit(RLIMIT_AS, rlim_t(memory));
#endif
  std::string reply;
  try {
    const std::string text = read_regular_file(path, name, kMaxMeshBytes, "a mesh");
    if (text.empty()) throw InputError(fmt::format("{}: empty file", name));
    std::string ext = std::filesystem::path(path).extension().string();
    for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    reply = encode_import_reply(read_with_assimp(text, ext, path, name));
  } catch (const InputError& e) {
    reply = encode_import_error(ImportStatus::kBadInput, e.what());
  } catch (const std::bad_alloc&) {
    reply = encode_import_error(ImportStatus::kOutOfMemory, "");
  } catch (const std::exception& e) {
    reply = encode_import_error(ImportStatus::kBadInput,
                                fmt::format("{}: the mesh importer failed: {}", name, e.what()));
  }
  return write_all(reply) ? 0 : 1;
}
