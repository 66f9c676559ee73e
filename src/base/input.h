// Files shadelab reads: regular files only, within a stated size, and TOML text checked for a
// nesting depth its parser can take before the parser sees it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace shadelab {

// The largest inputs shadelab reads (docs/cli.md, "Limits").
constexpr std::uint64_t kMaxSceneBytes = std::uint64_t(64) << 20;  // 64 MiB
constexpr std::uint64_t kMaxMeshBytes = std::uint64_t(4) << 30;    // 4 GiB
// Dotted keys and table headers deeper than this are refused before toml++ sees them: its
// parser recurses once per level and overflows the stack at ~10⁴ (its own limit covers arrays
// and inline tables only).
constexpr int kMaxKeyDepth = 64;

// Throws InputError ("name: …", exit 2) unless `path` is an existing regular file of at most
// `limit` bytes (`what` names the limit: "a scene", "a mesh"); returns its size. A device, a
// FIFO or a socket is refused without opening it.
std::uint64_t check_regular_file(const std::filesystem::path& path, const std::string& name,
                                 std::uint64_t limit, const char* what);

// The extension of `path`, lower-cased (".obj" for "Spider.OBJ"): what picks a file's format.
std::string lower_extension(const std::filesystem::path& path);

// check_regular_file(), then the whole file (opened without blocking, checked again once open).
std::string read_regular_file(const std::filesystem::path& path, const std::string& name,
                              std::uint64_t limit, const char* what);

// Throws InputError("name:line:col: …") where a dotted key or a table header in TOML `text`
// has more than kMaxKeyDepth parts.
void check_toml_key_depth(std::string_view text, const std::string& name);

}  // namespace shadelab
