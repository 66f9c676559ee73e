// What every fuzz target holds shadelab to: an input it refuses gets an InputError whose message
// is one line that starts with the input's name; anything else — another exception, a crash, a
// leak, a hang, an allocation out of proportion — is a defect libFuzzer reports.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

namespace shadelab::fuzz {

inline void expect_located_message(const std::string& message, const std::string& name) {
  if (message.rfind(name, 0) != 0 || message.find('\n') != std::string::npos) {
    std::fprintf(stderr, "fuzz: a message that is not one located line: %s\n", message.c_str());
    std::abort();
  }
}

[[noreturn]] inline void unexpected(const char* what) {
  std::fprintf(stderr, "fuzz: unexpected exception: %s\n", what);
  std::abort();
}

}  // namespace shadelab::fuzz
