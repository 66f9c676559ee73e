#include "image/output.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <new>
#include <thread>

#include <fmt/format.h>

#include "shadelab/error.h"

namespace shadelab {

namespace {

// The temporaries a fatal signal must remove. The handler may only read: each slot holds a
// strdup'ed path, set and cleared with atomic exchanges outside the handler.
constexpr int kSlots = 64;
std::atomic<char*> g_temporaries[kSlots];

int register_temporary(const std::string& path) {
  char* copy = ::strdup(path.c_str());
  if (!copy) throw std::bad_alloc();
  for (int i = 0; i < kSlots; ++i) {
    char* expected = nullptr;
    if (g_temporaries[i].compare_exchange_strong(expected, copy)) return i;
  }
  std::free(copy);
  return -1;  // more than kSlots open at once: still removed by the destructor, not by a signal
}

void unregister_temporary(int slot) {
  if (slot < 0) return;
  std::free(g_temporaries[slot].exchange(nullptr));
}

extern "C" void remove_temporaries_and_reraise(int sig) {
  for (auto& slot : g_temporaries)
    if (const char* p = slot.load()) ::unlink(p);
  ::signal(sig, SIG_DFL);
  ::raise(sig);  // delivered when the handler returns: the default action, 128 + sig
}

// Fault injection for the tests (docs/testing.md): SHADELAB_FAULT=stall-write pauses after
// the first piece of a file is written, so that a signal can arrive mid-write;
// SHADELAB_FAULT=oom-write fails the write there with std::bad_alloc.
void inject_write_fault() {
  const char* fault = std::getenv("SHADELAB_FAULT");
  if (!fault) return;
  if (std::strcmp(fault, "stall-write") == 0)
    std::this_thread::sleep_for(std::chrono::seconds(60));
  else if (std::strcmp(fault, "oom-write") == 0)
    throw std::bad_alloc();
}

std::string temporary_name(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(path);
  return (p.parent_path() / fmt::format(".{}.tmp.{}.{}{}", p.stem().string(), ::getpid(), counter++,
                                        p.extension().string()))
      .string();
}

std::string with_flag(const std::string& flag, const std::string& path) {
  return flag.empty() ? path : flag + " " + path;
}

void sync_directory(const std::string& path) {
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // durability of the rename only; the data itself is synced
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

std::string errno_text(int e) {
  return std::strerror(e);
}

void install_signal_cleanup() {
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction sa {};
    sa.sa_handler = remove_temporaries_and_reraise;
    sigemptyset(&sa.sa_mask);
    for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE}) {
      struct sigaction old {};
      // A signal the parent chose to ignore (nohup, a shell's background job) stays ignored,
      // and one the program handles itself (Python's SIGINT, when the library is its module)
      // stays its own.
      if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler != SIG_DFL) continue;
      ::sigaction(sig, &sa, nullptr);
    }
    ::signal(SIGXFSZ, SIG_IGN);  // write() then fails with EFBIG, reported as exit 3
  });
}

void check_output_file(const std::string& path, const std::string& flag) {
  const std::string name = with_flag(flag, path);
  if (path.empty()) throw InputError(fmt::format("{}: an empty output path", flag));
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw InputError(fmt::format("{}: is a directory", name));
    if (!S_ISREG(st.st_mode))
      throw InputError(
          fmt::format("{}: is not a regular file (a device, FIFO or socket); shadelab writes "
                      "only regular files",
                      name));
  } else if (errno != ENOENT && errno != ENOTDIR) {  // ENOTDIR: the parent, reported below
    throw InputError(fmt::format("{}: cannot be written: {}", name, errno_text(errno)));
  }
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const std::string d = dir.empty() ? "." : dir.string();
  if (::stat(d.c_str(), &st) != 0)
    throw InputError(errno == ENOENT
                         ? fmt::format("{}: directory '{}' does not exist", name, d)
                         : fmt::format("{}: directory '{}': {}", name, d, errno_text(errno)));
  if (!S_ISDIR(st.st_mode)) throw InputError(fmt::format("{}: '{}' is not a directory", name, d));
  // The only reliable test of "can create a file here" (read-only mounts, permissions, root):
  const std::string probe = temporary_name(path);
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw InputError(fmt::format("{}: cannot be written: {}", name, errno_text(errno)));
  ::close(fd);
  ::unlink(probe.c_str());
}

OutputFile::OutputFile(std::string path) : path_(std::move(path)), tmp_(temporary_name(path_)) {
  install_signal_cleanup();
  slot_ = register_temporary(tmp_);  // before creating it: a signal in between finds no file
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd_ < 0) {
    const int e = errno;
    unregister_temporary(slot_);
    throw RunError(fmt::format("{}: cannot be written: {}", path_, errno_text(e)));
  }
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_) ::unlink(tmp_.c_str());
  unregister_temporary(slot_);
}

void OutputFile::write(std::string_view bytes) {
  if (bytes.empty()) return;
  if (fd_ < 0) throw RunError(fmt::format("{}: written after it was closed", path_));
  constexpr std::size_t kPiece = std::size_t(1) << 20;
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_, bytes.data(), std::min(bytes.size(), kPiece));
    if (n < 0) {
      if (errno == EINTR) continue;
      throw RunError(fmt::format("{}: cannot be written: {}", path_, errno_text(errno)));
    }
    bytes.remove_prefix(std::size_t(n));
    if (!wrote_) {
      wrote_ = true;
      inject_write_fault();
    }
  }
}

void OutputFile::finish() {
  if (fd_ < 0) return;
  if (!wrote_) inject_write_fault();
  const int fd = fd_;
  fd_ = -1;
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    throw RunError(fmt::format("{}: cannot be written: {}", path_, errno_text(e)));
  }
  if (::close(fd) != 0)
    throw RunError(fmt::format("{}: cannot be written: {}", path_, errno_text(errno)));
}

void OutputFile::commit() {
  finish();
  if (::rename(tmp_.c_str(), path_.c_str()) != 0)
    throw RunError(fmt::format("{}: cannot be written: {}", path_, errno_text(errno)));
  committed_ = true;
  sync_directory(path_);
}

void commit_together(const std::vector<OutputFile*>& files) {
  for (OutputFile* file : files) file->finish();
  for (OutputFile* file : files) file->commit();
}

void write_file_atomically(const std::string& path, std::string_view bytes) {
  OutputFile file(path);
  file.write(bytes);
  file.commit();
}

}  // namespace shadelab
