#include "base/memory.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>

#include <fmt/format.h>

namespace shadelab {

std::uint64_t available_memory() {
  std::uint64_t available = std::numeric_limits<std::uint64_t>::max();
  if (std::FILE* f = std::fopen("/proc/meminfo", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f)) {
      unsigned long long kib = 0;
      if (std::sscanf(line, "MemAvailable: %llu kB", &kib) == 1) {
        available = std::uint64_t(kib) * 1024;
        break;
      }
    }
    std::fclose(f);
  }
  rlimit as{};
  if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY)
    available = std::min<std::uint64_t>(available, as.rlim_cur);
  return available;
}

std::string human_bytes(double bytes) {
  const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 5) bytes /= 1024.0, ++u;
  if (u == 0) return fmt::format("{:.0f} bytes", bytes);
  return bytes == double(std::uint64_t(bytes)) ? fmt::format("{:.0f} {}", bytes, units[u])
                                               : fmt::format("{:.3g} {}", bytes, units[u]);
}

}  // namespace shadelab
