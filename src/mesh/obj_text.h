// What the OBJ and MTL readers share: a logical line's words, numbers as a float holds them, and
// the walk over a text's logical lines (a '\' at a line's end continues it; '#' starts a comment).
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>
#include <string_view>
#include <system_error>

#include <fmt/format.h>

namespace shadelab::detail {

inline bool blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

// One logical line's words, read left to right.
class Words {
 public:
  explicit Words(std::string_view line) : rest_(line) {}
  std::string_view next() {
    std::size_t b = 0;
    while (b < rest_.size() && blank(rest_[b])) ++b;
    std::size_t e = b;
    while (e < rest_.size() && !blank(rest_[e])) ++e;
    const std::string_view w = rest_.substr(b, e - b);
    rest_ = rest_.substr(e);
    return w;
  }
  // What is left, without the white space round it (a file name may hold spaces).
  std::string_view rest() const {
    std::size_t b = 0, e = rest_.size();
    while (b < e && blank(rest_[b])) ++b;
    while (e > b && blank(rest_[e - 1])) --e;
    return rest_.substr(b, e - b);
  }

 private:
  std::string_view rest_;
};

// A number's word as a float: false when it is not a number or lies beyond a float's range. One
// too small for a float's least (1e-50) is 0 with its sign, as a float holds it, not an error.
inline bool parse_float(std::string_view w, float& out, bool* too_large = nullptr) {
  if (w.empty()) return false;
  const char* first = w.data();
  const char* last = w.data() + w.size();
  if (*first == '+') ++first;  // from_chars takes no leading '+'
  const auto [ptr, ec] = std::from_chars(first, last, out);
  if (ec == std::errc::result_out_of_range && ptr == last) {
    double d = 0;
    const auto wide = std::from_chars(first, last, d);
    const std::size_t e = w.find_first_of("eE");  // beyond a double too: the exponent's sign
    const bool tiny = wide.ec == std::errc()
                          ? std::abs(d) < 1.0
                          : e != std::string_view::npos && e + 1 < w.size() && w[e + 1] == '-';
    if (tiny) return out = *first == '-' ? -0.f : 0.f, true;
    if (too_large) *too_large = true;
    return false;
  }
  return ec == std::errc() && ptr == last;
}

// Up to `most` numbers into `out`; how many there were, or −1 when there are more or a word is
// not a number. A word that is not a number, beyond a float's range, or not finite ("inf",
// "nan"), is `error`.
inline int parse_floats(Words& words, float* out, int most, std::string* error = nullptr) {
  int n = 0;
  for (std::string_view w = words.next(); !w.empty(); w = words.next()) {
    if (n == most) return -1;
    bool too_large = false;
    if (!parse_float(w, out[n], &too_large)) {
      if (error)
        *error = too_large ? fmt::format("'{}' is beyond a float's range (±3.4e38)", w)
                           : fmt::format("'{}' is not a number", w);
      return -1;
    }
    if (!std::isfinite(out[n])) {
      if (error) *error = fmt::format("'{}' is not a finite number", w);
      return -1;
    }
    ++n;
  }
  return n;
}

// Calls f(line number, logical line) for each logical line of text[begin, end): a line ending
// in '\' goes on with the next (joined by a space), numbered by the line it starts on; the
// comment is cut off. Returns the number of physical lines.
template <class F>
std::size_t for_each_line(const std::string& text, std::size_t begin, std::size_t end, F&& f) {
  std::size_t line_no = 0, pos = begin;
  std::string joined;
  while (pos < end) {
    const std::size_t first = line_no + 1;
    std::string_view line;
    bool continued_once = false;
    for (;;) {
      const char* nl = static_cast<const char*>(std::memchr(text.data() + pos, '\n', end - pos));
      const std::size_t stop_at = nl ? std::size_t(nl - text.data()) : end;
      std::size_t stop = stop_at;
      if (stop > pos && text[stop - 1] == '\r') --stop;
      ++line_no;
      const bool continued = stop > pos && text[stop - 1] == '\\';
      const std::string_view part(text.data() + pos, stop - pos - (continued ? 1 : 0));
      pos = stop_at + 1;
      if (!continued && !continued_once) {
        line = part;
        break;
      }
      if (!continued_once) joined.clear();
      continued_once = true;
      joined.append(part.data(), part.size());
      if (!continued || pos >= end) {
        line = joined;
        break;
      }
      joined += ' ';
    }
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);
    f(first, line);
  }
  return line_no;
}

}  // namespace shadelab::detail
