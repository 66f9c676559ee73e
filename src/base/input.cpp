#include "base/input.h"

#include <cctype>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "base/memory.h"
#include "shadelab/error.h"

namespace shadelab {

namespace {

void refuse_kind(const struct stat& st, const std::string& name) {
  if (S_ISDIR(st.st_mode)) throw InputError(fmt::format("{}: is a directory", name));
  if (!S_ISREG(st.st_mode))
    throw InputError(fmt::format(
        "{}: is not a regular file (a device, FIFO or socket); shadelab reads only regular files",
        name));
}

void refuse_size(std::uint64_t size, const std::string& name, std::uint64_t limit,
                 const char* what) {
  if (size > limit)
    throw InputError(fmt::format("{}: {} is larger than the {} {} may be", name,
                                 human_bytes(double(size)), human_bytes(double(limit)), what));
}

}  // namespace

std::uint64_t check_regular_file(const std::filesystem::path& path, const std::string& name,
                                 std::uint64_t limit, const char* what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw InputError(errno == ENOENT
                         ? fmt::format("{}: no such file", name)
                         : fmt::format("{}: cannot be read: {}", name, std::strerror(errno)));
  refuse_kind(st, name);
  refuse_size(std::uint64_t(st.st_size), name, limit, what);
  return std::uint64_t(st.st_size);
}

std::string read_regular_file(const std::filesystem::path& path, const std::string& name,
                              std::uint64_t limit, const char* what) {
  check_regular_file(path, name, limit, what);
  // O_NONBLOCK: should the path have become a FIFO since, open() does not wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw InputError(fmt::format("{}: cannot be read: {}", name, std::strerror(errno)));
  struct stat st {};
  std::string text;
  try {
    if (::fstat(fd, &st) != 0)
      throw InputError(fmt::format("{}: cannot be read: {}", name, std::strerror(errno)));
    refuse_kind(st, name);
    refuse_size(std::uint64_t(st.st_size), name, limit, what);
    text.resize(std::size_t(st.st_size));
    std::size_t got = 0;
    while (got < text.size()) {
      const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0)
        throw InputError(fmt::format("{}: cannot be read: {}", name, std::strerror(errno)));
      if (n == 0) break;  // the file shrank while we read it
      got += std::size_t(n);
    }
    text.resize(got);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  return text;
}

// A conservative lexer: outside strings and comments, it counts the dots of each run of key
// parts ("a.b.c", "a . 'b' . \"c\""); any other character ends the run. Only a key can hold
// more than one such dot (a float has one, a date none), so a long run is always a deep key.
void check_toml_key_depth(std::string_view text, const std::string& name) {
  int dots = 0;
  std::size_t line = 1, column = 1, run_line = 1, run_column = 1;
  auto advance = [&](std::size_t& i) {
    if (text[i] == '\n')
      ++line, column = 1;
    else
      ++column;
    ++i;
  };
  auto bare = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  };
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '"' || c == '\'') {
      // A string: "…" with escapes, '…' literal, or their triple-quoted multi-line forms.
      const bool triple = text.compare(i, 3, std::string(3, c)) == 0;
      for (int k = 0; k < (triple ? 3 : 1); ++k) advance(i);
      while (i < text.size()) {
        if (c == '"' && text[i] == '\\' && i + 1 < text.size()) {
          advance(i), advance(i);
          continue;
        }
        if (!triple && text[i] == '\n') break;  // unterminated: toml++ reports it
        if (text[i] == c && (!triple || text.compare(i, 3, std::string(3, c)) == 0)) {
          for (int k = 0; k < (triple ? 3 : 1); ++k) advance(i);
          break;
        }
        advance(i);
      }
      continue;  // a quoted key part: the run goes on
    }
    if (c == '#') {
      while (i < text.size() && text[i] != '\n') advance(i);
      continue;
    }
    if (c == '.') {
      if (dots == 0) run_line = line, run_column = column;
      if (++dots > kMaxKeyDepth)
        throw InputError(fmt::format("{}:{}:{}: a key nested more than {} levels deep", name,
                                     run_line, run_column, kMaxKeyDepth));
    } else if (!bare(c) && c != ' ' && c != '\t') {
      dots = 0;
    }
    advance(i);
  }
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace shadelab
