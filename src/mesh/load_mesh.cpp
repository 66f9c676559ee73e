// load_mesh: OFF, PLY and OBJ by shadelab's own readers in this process; every other format by the
// importer process (src/import/), spawned for the one file under a memory limit, a CPU limit and a
// wall-clock timeout, its reply decoded with every count checked (mesh_wire.h).
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <cctype>
#include <exception>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "base/companion.h"
#include "base/input.h"
#include "base/memory.h"
#include "base/parallel.h"
#include "image/texture_io.h"
#include "mesh/mesh_wire.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/mesh.h"

extern char** environ;

namespace shadelab {

namespace {

std::string importer_path() {
#ifdef SHADELAB_IMPORTER_BUILD_PATH
  const char* build_path = SHADELAB_IMPORTER_BUILD_PATH;
#else
  const char* build_path = nullptr;
#endif
  return find_companion("shadelab-import", "mesh importer", "SHADELAB_IMPORTER", build_path, true);
}

// The resident size of process `pid`, from /proc/PID/statm.
std::uint64_t resident_bytes(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/statm", pid));
  std::uint64_t size = 0, resident = 0;
  in >> size >> resident;
  return resident * std::uint64_t(::sysconf(_SC_PAGESIZE));
}

const char* signal_name(int sig) {
  switch (sig) {
    case SIGSEGV:
      return "SIGSEGV";
    case SIGBUS:
      return "SIGBUS";
    case SIGABRT:
      return "SIGABRT";
    case SIGFPE:
      return "SIGFPE";
    case SIGILL:
      return "SIGILL";
    case SIGKILL:
      return "SIGKILL";
    case SIGXCPU:
      return "SIGXCPU";
    default:
      return "";
  }
}

}  // namespace

ImportLimits import_limits(std::uint64_t file_bytes) {
  ImportLimits l;
  // Assimp's PLY reader builds a whole document of the file before the mesh: ~40 bytes of
  // memory a byte of binary PLY, the most of the formats measured (docs/cli.md, "Limits").
  const double wanted = 256.0 * (1 << 20) + 64.0 * double(file_bytes);
  l.memory_bytes = std::uint64_t(std::min(wanted, 0.9 * double(available_memory())));
  double base = 10.0;
  if (const char* env = std::getenv("SHADELAB_IMPORT_TIMEOUT"); env && *env) {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    if (*end == '\0' && std::isfinite(v) && v > 0) base = v;
  }
  // Assimp reads ASCII formats at 20–60 MB/s here; a second per 4 MiB leaves room for a slow
  // machine.
  l.seconds = base + double(file_bytes) / double(4 << 20);
  return l;
}

namespace {

// The importer started on `path` with its stdout on a pipe (returned in `out`; stdin and, but in
// a sanitized build, stderr on /dev/null), with no signal handler or mask of ours.
pid_t spawn_importer(const std::filesystem::path& path, const std::string& name,
                     const ImportLimits& limits, int& out) {
  const std::string helper = importer_path();
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw RunError(
        fmt::format("{}: cannot start the mesh importer: {}", name, std::strerror(errno)));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
#if !defined(__SANITIZE_ADDRESS__)
  // Assimp may print; shadelab's message is the one line. (A sanitized build shows the
  // importer's own reports.)
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
#endif
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t all, none;
  sigfillset(&all);
  sigemptyset(&none);
  posix_spawnattr_setsigdefault(&attr, &all);  // no handler or ignored signal of ours carries over
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
  const std::string file = path.string(), memory = std::to_string(limits.memory_bytes),
                    cpu = std::to_string(std::uint64_t(std::ceil(limits.seconds)));
  const char* argv[] = {helper.c_str(), file.c_str(), name.c_str(),
                        memory.c_str(), cpu.c_str(),  nullptr};
  char** envp = environ;
#if defined(__SANITIZE_ADDRESS__)
  // A sanitized importer dies of a signal as a release one does (not of a report and exit 1),
  // and does not report the leaks Assimp has on failed imports.
  std::vector<std::string> env_text;
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, "ASAN_OPTIONS=", 13) != 0) env_text.emplace_back(*e);
  const char* asan = std::getenv("ASAN_OPTIONS");
  env_text.push_back(
      fmt::format("ASAN_OPTIONS={}{}detect_leaks=0:handle_segv=0:handle_sigbus=0:handle_abort=0:"
                  "handle_sigfpe=0:handle_sigill=0",
                  asan ? asan : "", asan && *asan ? ":" : ""));
  std::vector<char*> env_ptrs;
  for (auto& e : env_text) env_ptrs.push_back(e.data());
  env_ptrs.push_back(nullptr);
  envp = env_ptrs.data();
#endif
  pid_t pid = 0;
  const int spawned =
      ::posix_spawn(&pid, helper.c_str(), &actions, &attr, const_cast<char* const*>(argv), envp);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  ::close(fds[1]);
  if (spawned != 0) {
    ::close(fds[0]);
    throw RunError(fmt::format("{}: cannot start the mesh importer {}: {}", name, helper,
                               std::strerror(spawned)));
  }
  out = fds[0];
  return pid;
}

// The importer's reply, read while watching the clock and its memory; it is killed, and the
// failure thrown as InputError, when it passes either limit. Returns its wait status.
int watch_importer(pid_t pid, int out, const std::string& name, const ImportLimits& limits,
                   std::string& reply) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::duration<double>(limits.seconds);
  const std::string gave_up =
      fmt::format("{}: the mesh importer gave up after {:.0f} s", name, limits.seconds);
  std::string failure;  // set when we stop the importer
  bool open = true;
  char buffer[1 << 16];
  while (open) {
    pollfd p{out, POLLIN, 0};
    const int ready = ::poll(&p, 1, 20);
    if (ready > 0) {
      const ssize_t n = ::read(out, buffer, sizeof buffer);
      if (n > 0) {
        reply.append(buffer, std::size_t(n));
      } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
        open = false;
      }
    }
    if (Clock::now() > deadline) {
      failure = gave_up;
    } else if (resident_bytes(pid) > limits.memory_bytes || reply.size() > limits.memory_bytes) {
      failure = fmt::format("{}: the mesh importer needed more than {} of memory", name,
                            human_bytes(double(limits.memory_bytes)));
    }
    if (!failure.empty()) {
      ::kill(pid, SIGKILL);
      break;
    }
  }
  ::close(out);
  int status = 0;
  // Its output closed: it is exiting, or it closed stdout and goes on; the deadline holds.
  while (::waitpid(pid, &status, failure.empty() ? WNOHANG : 0) == 0) {
    if (Clock::now() > deadline) {
      failure = gave_up;
      ::kill(pid, SIGKILL);
    } else {
      ::usleep(2000);
    }
  }
  if (!failure.empty()) throw InputError(failure);
  return status;
}

// The mesh of an importer that ended with `status` and sent `reply`; its failures as InputError.
Mesh decode_importer(int status, const std::string& reply, const std::string& name,
                     const ImportLimits& limits) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    if (sig == SIGXCPU)
      throw InputError(fmt::format("{}: the mesh importer gave up after {:.0f} s of CPU time", name,
                                   std::ceil(limits.seconds)));
    const char* what = signal_name(sig);
    throw InputError(fmt::format("{}: the mesh importer crashed (signal {}{}{})", name, sig,
                                 *what ? ", " : "", what));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw InputError(fmt::format("{}: the mesh importer failed (exit status {})", name,
                                 WIFEXITED(status) ? WEXITSTATUS(status) : -1));
  ImportReply r;
  try {
    r = decode_import_reply(reply);
  } catch (const RunError& e) {
    throw InputError(fmt::format("{}: {}", name, e.what()));
  }
  if (r.status == ImportStatus::kBadInput) throw InputError(r.message);
  if (r.status == ImportStatus::kOutOfMemory)
    throw InputError(fmt::format("{}: the mesh importer ran out of memory (its limit is {})", name,
                                 human_bytes(double(limits.memory_bytes))));
  return std::move(r.mesh);
}

}  // namespace

Mesh import_isolated(const std::filesystem::path& path, const std::string& name,
                     const ImportLimits& limits) {
  int out = -1;
  const pid_t pid = spawn_importer(path, name, limits, out);
  std::string reply;
  const int status = watch_importer(pid, out, name, limits, reply);
  return decode_importer(status, reply, name, limits);
}

std::uint64_t estimate_mesh_triangles(const std::filesystem::path& path) {
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return 1;
  std::ifstream in(path, std::ios::binary);
  std::string head(std::size_t(std::min<std::uint64_t>(size, 64 * 1024)), '\0');
  in.read(head.data(), std::streamsize(head.size()));
  head.resize(std::size_t(in.gcount()));
  const std::string ext = lower_extension(path);
  std::uint64_t n = size / 32;
  if (ext == ".ply") {
    if (const std::size_t at = head.find("element face "); at != std::string::npos)
      n = std::strtoull(head.c_str() + at + 13, nullptr, 10);
  } else if (ext == ".off") {
    // "OFF" (perhaps with its counts on the same line), then the vertex and face counts.
    std::istringstream words(head);
    std::string word;
    std::uint64_t counts[2] = {0, 0};
    int have = 0;
    while (have < 2 && words >> word) {
      if (word[0] == '#') {
        std::getline(words, word);
        continue;
      }
      if (std::isdigit(static_cast<unsigned char>(word[0]))) counts[have++] = std::strtoull(word.c_str(), nullptr, 10);
    }
    if (have == 2) n = counts[1];
  } else if (ext == ".stl" && size >= 84 && head.size() >= 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, head.data() + 80, sizeof count);
    if (84 + 50 * std::uint64_t(count) == size) n = count;
  }
  return std::max<std::uint64_t>(n, 1);
}

namespace {

// "material 'wood'" (or by its number when the file gives it no name).
std::string material_called(const Mesh& mesh, std::size_t i) {
  return i < mesh.material_names.size() && !mesh.material_names[i].empty()
             ? fmt::format("material '{}'", mesh.material_names[i])
             : fmt::format("material {}", i);
}

// Gives each material its base-colour texture (texture_io.h), each file once, in material order:
// an embedded image from its bytes in memory, `get(file, where, bytes)` with `bytes` its bytes
// (nullptr for a file). Warnings and errors as a texture meets them, in material order.
template <class Get>
void assign_textures(Mesh& mesh, const std::string& name, Get&& get) {
  mesh.textures.assign(mesh.texture_files.size(), nullptr);
  std::map<std::string, std::shared_ptr<const Texture>> decoded;
  std::set<std::string> unreadable;  // files already warned about
  for (std::size_t i = 0; i < mesh.texture_files.size(); ++i) {
    const std::string& file = mesh.texture_files[i];
    if (file.empty() || unreadable.count(file)) continue;
    std::shared_ptr<const Texture>& t = decoded[file];
    if (!t) {
      const std::string where =
          fmt::format("{}: the texture of {}", name, material_called(mesh, i));
      if (file == Mesh::kEmptyTexture) {
        mesh.warnings.push_back(
            fmt::format("{} is an embedded image of no bytes: the material is untextured", where));
        continue;
      }
      if (file[0] == '*') {
        char* end = nullptr;
        const unsigned long n = std::strtoul(file.c_str() + 1, &end, 10);
        if (*end != '\0' || n >= mesh.embedded.size())
          throw InputError(fmt::format("{} is embedded image {}, which the file does not have",
                                       where, file.substr(1)));
        if (mesh.embedded[n].empty()) {
          mesh.warnings.push_back(fmt::format(
              "{} is embedded image {}, of no bytes: the material is untextured", where, n));
          continue;
        }
        t = get(file, fmt::format("{} (embedded image {})", where, n), &mesh.embedded[n]);
      } else {
        // A texture file that is missing or cannot be decoded is a warning, the material
        // untextured; one refused for its size is an error.
        try {
          t = get(file, fmt::format("{}: {}", where, file), nullptr);
        } catch (const TextureLimitError&) {
          throw;
        } catch (const InputError& e) {
          mesh.warnings.push_back(fmt::format("{}: the material renders untextured", e.what()));
          unreadable.insert(file);
          continue;
        }
      }
    }
    mesh.textures[i] = t;
  }
}

// Texture files that are one file (a symlink and its target, two spellings of one path) named
// as the first material names it, so that the file is decoded once (an 18000² PNG reached both
// ways took 1.9 GB). A file that cannot be stat'ed keeps its name: it fails in its turn.
void same_files_one_name(Mesh& mesh) {
  std::map<std::pair<dev_t, ino_t>, std::string> first;
  for (std::string& file : mesh.texture_files) {
    if (file.empty() || file[0] == '*' || file == Mesh::kEmptyTexture) continue;
    struct stat st {};
    if (::stat(file.c_str(), &st) != 0) continue;
    file = first.try_emplace({st.st_dev, st.st_ino}, file).first->second;
  }
}

// A texture decoded ahead, on one of several threads: what it gave (or threw) and the bytes it
// charged its budget.
struct Decoded {
  std::string where;
  const std::string* bytes = nullptr;  // an embedded image's; nullptr: a file
  std::shared_ptr<const Texture> texture;  // nullptr: not PNG or JPEG, for the image module
  std::uint64_t charged = 0;
  std::exception_ptr error;
};

// Decodes every PNG and JPEG texture of the mesh at once, on the threads there are, each
// admitted against what the others took of the budget before its texels are allocated; then
// gives them to the materials in order, charging `budget` and meeting warnings and errors
// exactly as one texture after another would. When the textures together did not fit, the
// textures are decoded again one after another, so that the refusal is the one a sequential
// decode makes.
void load_textures(Mesh& mesh, const std::string& name, TextureBudget& budget) {
  same_files_one_name(mesh);
  const auto one_by_one = [&](const std::string& file, const std::string& where,
                              const std::string* bytes) {
    return bytes ? decode_texture(*bytes, where, budget) : read_texture(file, where, budget);
  };
  // Which textures there are, each named as its first material names it.
  std::map<std::string, Decoded> ahead;
  const std::size_t warned = mesh.warnings.size();
  try {
    assign_textures(mesh, name, [&](const std::string& file, const std::string& where,
                                    const std::string* bytes) {
      ahead.try_emplace(file, Decoded{where, bytes, nullptr, 0, nullptr});
      return std::shared_ptr<const Texture>();
    });
  } catch (const InputError&) {  // an embedded image that is not there: met in its turn
    ahead.clear();
  }
  mesh.warnings.resize(warned);  // the pass that gives the textures gives them again
  if (ahead.size() < 2) {
    assign_textures(mesh, name, one_by_one);
    mesh.embedded.clear();
    return;
  }
  std::vector<std::pair<const std::string, Decoded>*> jobs;  // the files and their decodes
  for (auto& job : ahead) jobs.push_back(&job);
  std::atomic<std::uint64_t> together{budget.used};
  std::atomic<bool> refused{false};
  parallel_for_dynamic(0, std::ptrdiff_t(jobs.size()), [&](std::ptrdiff_t j, int) {
    const std::string& file = jobs[std::size_t(j)]->first;
    Decoded& d = jobs[std::size_t(j)]->second;
    TextureBudget mine{0, budget.limit, &together};
    try {
      d.texture = d.bytes ? decode_texture(*d.bytes, d.where, mine)
                          : read_texture_in_process(file, d.where, mine);
    } catch (const TextureLimitError&) {
      refused = true;
    } catch (...) {
      d.error = std::current_exception();
    }
    d.charged = mine.used;
  });
  if (refused) {  // one after another, as the refusal must be the same whatever the threads
    ahead.clear();
    assign_textures(mesh, name, one_by_one);
  } else {
    assign_textures(mesh, name, [&](const std::string& file, const std::string& where,
                                    const std::string*) {
      Decoded& d = ahead.at(file);
      if (d.error) std::rethrow_exception(d.error);
      if (!d.texture) return read_texture(file, where, budget);  // the image module's formats
      charge_texture(*d.texture, d.charged, where, budget);
      return d.texture;
    });
  }
  mesh.embedded.clear();
}

}  // namespace

Mesh load_mesh(const std::filesystem::path& path) {
  TextureBudget budget;
  return load_mesh(path, &budget);
}

Mesh load_mesh(const std::filesystem::path& path, TextureBudget* textures) {
  const std::string name = path.string();
  const std::uint64_t size = check_regular_file(path, name, kMaxMeshBytes, "a mesh");
  if (size == 0) throw InputError(fmt::format("{}: empty file", name));
  const std::string ext = lower_extension(path);
  Mesh mesh = ext == ".off"
                  ? detail::read_off(read_regular_file(path, name, kMaxMeshBytes, "a mesh"), name)
              : ext == ".ply"
                  ? detail::read_ply(read_regular_file(path, name, kMaxMeshBytes, "a mesh"), name)
              : ext == ".obj"
                  ? detail::read_obj(read_regular_file(path, name, kMaxMeshBytes, "a mesh"), name,
                                     path.parent_path())
                  : import_isolated(path, name, import_limits(size));
  for (std::size_t i = 0; i < mesh.materials.size(); ++i) {
    const Material& m = mesh.materials[i];
    for (const glm::vec3& c : {m.ka, m.kd, m.ks})
      if (!std::isfinite(c.x + c.y + c.z) || c.x < 0 || c.y < 0 || c.z < 0)
        throw InputError(
            fmt::format("{}: material {}: colours must be finite and ≥ 0, not ({}, {}, {})", name,
                        i, c.x, c.y, c.z));
    if (!std::isfinite(m.ns) || m.ns < 0)
      throw InputError(fmt::format("{}: material {}: the exponent must be finite and ≥ 0, not {}",
                                   name, i, m.ns));
  }
  if (mesh.concave_fanned > 0)
    mesh.warnings.push_back(fmt::format(
        "{}: {} concave face{} of more than 1024 corners, cut as a fan from the first corner: "
        "{} may cover more than the face",
        name, mesh.concave_fanned, mesh.concave_fanned == 1 ? "" : "s",
        mesh.concave_fanned == 1 ? "it" : "they"));
  check_mesh(mesh, name);
  for (std::size_t i = 0; i < mesh.uvs.size(); ++i)
    if (!std::isfinite(mesh.uvs[i].x + mesh.uvs[i].y))
      throw InputError(fmt::format("{}: texture coordinate {} is not finite", name, i));
  weld_positions(mesh);
  remove_degenerate(mesh);
  check_mesh(mesh, name);
  if (textures) {
    load_textures(mesh, name, *textures);
  } else {
    mesh.texture_files.clear();
    mesh.embedded.clear();
  }
  return mesh;
}

}  // namespace shadelab
