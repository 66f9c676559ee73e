#include "cores/embree_isa.h"

#include <embree3/rtcore.h>

#include <cpuid.h>

#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

#include "shadelab/error.h"

namespace shadelab {

namespace {

struct CpuFeatures {
  bool sse2 = false, sse42 = false, popcnt = false, avx = false, avx2 = false, fma = false,
       f16c = false, rdrand = false, bmi1 = false, bmi2 = false, lzcnt = false;
  bool avx512f = false, avx512dq = false, avx512cd = false, avx512bw = false, avx512vl = false;
  bool ymm_saved = false, zmm_saved = false;  // the OS saves the registers (XCR0)
};

// The bits Embree's getCPUFeatures reads (common/sys/sysinfo.cpp), read the same way.
CpuFeatures read_cpu_features() {
  CpuFeatures f;
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return f;
  f.sse2 = d & (1u << 26);
  f.sse42 = c & (1u << 20);
  f.popcnt = c & (1u << 23);
  f.fma = c & (1u << 12);
  f.avx = c & (1u << 28);
  f.f16c = c & (1u << 29);
  f.rdrand = c & (1u << 30);
  if (c & (1u << 27)) {  // OSXSAVE: XCR0 says which register states the OS saves
    unsigned lo = 0, hi = 0;
    __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    f.ymm_saved = (lo & 0x6) == 0x6;
    f.zmm_saved = f.ymm_saved && (lo & 0xe0) == 0xe0;
  }
  if (__get_cpuid_count(7, 0, &a, &b, &c, &d)) {
    f.bmi1 = b & (1u << 3);
    f.avx2 = b & (1u << 5);
    f.bmi2 = b & (1u << 8);
    f.avx512f = b & (1u << 16);
    f.avx512dq = b & (1u << 17);
    f.avx512cd = b & (1u << 28);
    f.avx512bw = b & (1u << 30);
    f.avx512vl = b & (1u << 31);
  }
  if (__get_cpuid(0x80000001, &a, &b, &c, &d)) f.lzcnt = c & (1u << 5);
  return f;
}

const CpuFeatures& cpu() {
  static const CpuFeatures f = read_cpu_features();
  return f;
}

std::string cpu_name() {
  unsigned r[12] = {};
  unsigned top = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(0x80000000, &top, &b, &c, &d) || top < 0x80000004) return "unknown CPU";
  for (unsigned i = 0; i < 3; ++i)
    __get_cpuid(0x80000002 + i, &r[4 * i], &r[4 * i + 1], &r[4 * i + 2], &r[4 * i + 3]);
  char text[49] = {};
  std::memcpy(text, r, 48);
  std::string name(text);
  while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
  const std::size_t first = name.find_first_not_of(' ');
  return first == std::string::npos ? "unknown CPU" : name.substr(first);
}

constexpr EmbreeIsa kAll[] = {EmbreeIsa::Sse2, EmbreeIsa::Sse42, EmbreeIsa::Avx, EmbreeIsa::Avx2,
                              EmbreeIsa::Avx512};

// Embree's name for a kernel set (string_to_cpufeatures), with the aliases it takes.
bool parse_isa(std::string_view name, EmbreeIsa& isa) {
  std::string lower(name);
  for (char& ch : lower) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  if (lower == "sse42") lower = "sse4.2";
  for (EmbreeIsa i : kAll)
    if (lower == name_of(i)) return isa = i, true;
  return false;
}

// Each `key=value` of a configuration, in order (Embree separates settings by commas or
// blanks).
template <class F>
void for_each_setting(std::string_view config, F&& f) {
  std::size_t i = 0;
  while (i < config.size()) {
    while (i < config.size() && (config[i] == ',' || std::isspace(static_cast<unsigned char>(config[i]))))
      ++i;
    std::size_t j = i;
    while (j < config.size() && config[j] != ',' && !std::isspace(static_cast<unsigned char>(config[j])))
      ++j;
    if (j > i) {
      const std::string_view s = config.substr(i, j - i);
      const std::size_t eq = s.find('=');
      f(s.substr(0, eq), eq == std::string_view::npos ? std::string_view() : s.substr(eq + 1));
    }
    i = j;
  }
}

}  // namespace

const char* name_of(EmbreeIsa isa) {
  switch (isa) {
    case EmbreeIsa::Sse2:
      return "sse2";
    case EmbreeIsa::Sse42:
      return "sse4.2";
    case EmbreeIsa::Avx:
      return "avx";
    case EmbreeIsa::Avx2:
      return "avx2";
    case EmbreeIsa::Avx512:
      return "avx512";
  }
  return "?";
}

bool cpu_runs(EmbreeIsa isa) {
  const CpuFeatures& f = cpu();
  const bool sse42 = f.sse2 && f.sse42 && f.popcnt;
  const bool avx = sse42 && f.avx && f.ymm_saved;
  const bool avx2 = avx && f.f16c && f.rdrand && f.avx2 && f.fma && f.bmi1 && f.bmi2 && f.lzcnt;
  switch (isa) {
    case EmbreeIsa::Sse2:
      return f.sse2;
    case EmbreeIsa::Sse42:
      return sse42;
    case EmbreeIsa::Avx:
      return avx;
    case EmbreeIsa::Avx2:
      return avx2;
    case EmbreeIsa::Avx512:
      return avx2 && f.zmm_saved && f.avx512f && f.avx512dq && f.avx512cd && f.avx512bw &&
             f.avx512vl;
  }
  return false;
}

EmbreeIsa cpu_embree_isa() {
  EmbreeIsa best = EmbreeIsa::Sse2;
  for (EmbreeIsa i : kAll)
    if (cpu_runs(i)) best = i;
  return best;
}

std::string embree_user_config() {
  const char* env = std::getenv("SHADELAB_EMBREE_CONFIG");
  const std::string config = env ? env : "";
  for_each_setting(config, [](std::string_view key, std::string_view value) {
    if (key != "isa" && key != "max_isa") return;
    EmbreeIsa isa{};
    if (!parse_isa(value, isa))
      throw InputError(fmt::format(
          "SHADELAB_EMBREE_CONFIG: {}={}: not one of Embree's kernel sets (sse2, sse4.2, avx, "
          "avx2, avx512)",
          key, value));
    if (key == "isa" && !cpu_runs(isa))
      throw InputError(fmt::format(
          "SHADELAB_EMBREE_CONFIG: isa={}: this CPU ({}) cannot run it; it runs up to {}", value,
          cpu_name(), name_of(cpu_embree_isa())));
  });
  return config;
}

EmbreeIsa embree_isa(std::string_view user_config) {
  EmbreeIsa isa = cpu_embree_isa();
  // As Embree reads them, in order: isa= sets the kernels, max_isa= caps them.
  for_each_setting(user_config, [&](std::string_view key, std::string_view value) {
    EmbreeIsa named{};
    if ((key != "isa" && key != "max_isa") || !parse_isa(value, named)) return;
    if (key == "isa")
      isa = named;
    else if (named < isa)
      isa = named;
  });
  return isa;
}

std::string embree_device_config(int threads, const std::string& user_config) {
  std::string config = threads > 0 ? fmt::format("threads={}", threads) : std::string();
  if (!user_config.empty()) config += (config.empty() ? "" : ",") + user_config;
  return config;
}

std::string embree_device_config(int threads) {
  return embree_device_config(threads, embree_user_config());
}

std::string embree_summary() {
  std::string user;
  try {
    user = embree_user_config();
  } catch (const InputError& e) {
    return fmt::format("Embree {}.{}.{}: {}", RTC_VERSION_MAJOR, RTC_VERSION_MINOR,
                       RTC_VERSION_PATCH, e.what());
  }
  return fmt::format("Embree {}.{}.{}, {} kernels{} (CPU: {}, up to {})", RTC_VERSION_MAJOR,
                     RTC_VERSION_MINOR, RTC_VERSION_PATCH, name_of(embree_isa(user)),
                     user.empty() ? "" : fmt::format(" by SHADELAB_EMBREE_CONFIG={}", user),
                     cpu_name(), name_of(cpu_embree_isa()));
}

}  // namespace shadelab
