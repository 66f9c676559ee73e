// The rules of the commands' arguments, one place each: the CLI's flags (main.cpp builds its
// validators from them) and the commands themselves (which check every argument they are given,
// for the Python module, which calls them without a command line) ask the same functions, so
// that no value the CLI refuses reaches the library from Python. Each rule says why a value is
// refused ("must be an integer from 2 to 4096"), or "" when it is not; the front end names it
// (`--tessellation: -1: …`, `tessellation=-1: …`).
#pragma once

#include <cmath>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "base/words.h"
#include "shadelab/error.h"
#include "shadelab/scene.h"

namespace shadelab::app {

struct IntRange {
  long long lo, hi;
};
inline constexpr IntRange kImageSideRange{1, kMaxImageSide};
inline constexpr IntRange kThreadsRange{0, 1024};
inline constexpr IntRange kTessellationRange{2, 4096};
inline constexpr IntRange kRepeatRange{1, 10000};        // render's and compare's frames
inline constexpr IntRange kSweepRepeatRange{1, 1000};    // a sweep's frames a combination
inline constexpr IntRange kShadowMapRange{kMinShadowMap, kMaxShadowMap};

inline std::string range_problem(long long v, IntRange r) {
  if (v >= r.lo && v <= r.hi) return "";
  return fmt::format("must be an integer from {} to {}", r.lo, r.hi);
}

inline std::string spp_rule(long long v) {
  const char* p = spp_problem(v);
  return p ? p : "";
}

// A finite number in [lo, hi]: NaN and ±inf refused. The bounds as a reader writes them: "≥ 0",
// not 0 to 1.79769e+308.
inline std::string number_problem(double v, double lo, double hi) {
  if (std::isfinite(v) && v >= lo && v <= hi) return "";
  if (std::isinf(hi)) return fmt::format("must be a finite number ≥ {}", lo);
  if (hi == double(std::numeric_limits<float>::max()))
    return fmt::format("must be a finite number ≥ {} (and at most 3.4e38, a float's range)", lo);
  return fmt::format("must be a finite number from {} to {}", lo, hi);
}

// A flag's text as a number: the whole of it, or NaN (which every number rule refuses).
inline double parse_number(const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    return used == text.size() ? v : NAN;
  } catch (const std::exception&) {
    return NAN;
  }
}

// compare's thresholds.
inline std::string fail_problem(double v) { return number_problem(v, 0.0, HUGE_VAL); }
inline std::string fail_percent_problem(double v) { return number_problem(v, 0.0, 100.0); }
inline std::string diff_scale_problem(double v) { return number_problem(v, 1e-12, HUGE_VAL); }

// Throws InputError "FLAG: WHY, not 'VALUE'", as CLI11 words a validator's refusal, when `why`
// is not empty.
template <class T>
void require(const char* flag, const std::string& why, const T& value) {
  if (!why.empty()) throw InputError(fmt::format("{}: {}, not '{}'", flag, why, value));
}

// One of `choices` (a core's, a shading mode's name …), or why not.
inline std::string choice_problem(const std::string& v, const std::vector<std::string>& choices) {
  for (const std::string& c : choices)
    if (v == c) return "";
  return "must be one of " + join_quoted(choices);
}

// Why `v` is not one of `choices`, as the flag's message goes on after its name: "must be one of
// 'flat', 'gouraud' or 'phong', not 'phongg' (did you mean 'phong'?)"; "" for one of them.
inline std::string choice_refusal(const std::string& v, const std::vector<std::string>& choices) {
  const std::string why = choice_problem(v, choices);
  return why.empty() ? "" : fmt::format("{}, not '{}'{}", why, v, suggestion(v, choices));
}

// Throws InputError "FLAG: " + choice_refusal(v, choices) for a value that is none of them.
inline void require_choice(const char* flag, const std::string& v,
                           const std::vector<std::string>& choices) {
  if (const std::string why = choice_refusal(v, choices); !why.empty())
    throw InputError(fmt::format("{}: {}", flag, why));
}

// The --up values: an axis and its sign.
inline const std::vector<std::string> kUpAxes = {"+y", "-y", "+z", "-z", "+x", "-x"};

}  // namespace shadelab::app
