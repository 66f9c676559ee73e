#include "base/words.h"

#include <algorithm>

#include <fmt/format.h>

namespace shadelab {

namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

// " (did you mean 'x'?)" when a known word is close to `word`, else "".
std::string suggestion(const std::string& word, const std::vector<std::string>& known) {
  std::size_t best = std::max<std::size_t>(2, word.size() / 3) + 1;
  std::string pick;
  for (const std::string& k : known) {
    const std::size_t d = edit_distance(word, k);
    if (d < best) best = d, pick = k;
  }
  return pick.empty() ? "" : fmt::format(" (did you mean '{}'?)", pick);
}

std::string join_quoted(const std::vector<std::string>& words) {
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i)
    s += (i ? (i + 1 == words.size() ? " or '" : ", '") : "'") + words[i] + "'";
  return s;
}

std::string_view utf8_prefix(std::string_view text, std::size_t bytes) {
  if (text.size() <= bytes) return text;
  std::size_t end = bytes;
  // Back off the continuation bytes (10xxxxxx) of a character the cut would split.
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  return text.substr(0, end);
}

}  // namespace shadelab
