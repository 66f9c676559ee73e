// Warnings of one kind capped: a reader keeps the first few of each kind it gives, counts the
// rest, and ends with one line that says how many more there were. A file of a million lines of
// one defect costs a handful of lines, not a gigabyte of messages.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

namespace shadelab {

class CappedWarnings {
 public:
  static constexpr std::size_t kPerKind = 10;

  explicit CappedWarnings(std::vector<std::string>& out) : out_(out) {}

  // Adds make() (a located message) as a warning of `kind` while fewer than kPerKind of that
  // kind are in; otherwise only counts it (make is not called).
  template <class Make>
  void add(const std::string& kind, Make&& make) {
    if (++count_[kind] <= kPerKind) out_.push_back(std::forward<Make>(make)());
  }

  // "NAME: … and N more warnings like these (KIND)" for each kind that went over, in the
  // kinds' order.
  void close(const std::string& name) {
    for (const auto& [kind, n] : count_)
      if (n > kPerKind)
        out_.push_back(fmt::format("{}: … and {} more warnings like these ({})", name,
                                   n - kPerKind, kind));
    count_.clear();
  }

 private:
  std::vector<std::string>& out_;
  std::map<std::string, std::size_t> count_;
};

}  // namespace shadelab
