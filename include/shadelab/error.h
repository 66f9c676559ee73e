// Errors and exit codes. Every error a user can cause is an InputError whose message already
// says where ("scene.toml:12:5: lights[0].intensity must be >= 0"); the CLI prints it on one
// line and exits with kExitBadInput.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace shadelab {

enum ExitCode : int {
  kExitOk = 0,
  kExitCompareFailed = 1,  // `compare`: the images differ by more than allowed
  kExitBadInput = 2,       // invalid input or usage
  kExitRunFailure = 3,     // failure while running: out of memory, Embree device error, I/O
};

// `text` with its control characters written as escapes (\n, \t, \x01): a message that quotes
// a file's bytes stays one line. Idempotent.
std::string printable(std::string_view text);

// Bad input: a scene, a mesh, a flag. The message names the place; it is one line whatever
// the input quoted in it holds.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(printable(what)) {}
};

// A failure that is not the input's fault: a device error, a write that failed.
class RunError : public std::runtime_error {
 public:
  explicit RunError(const std::string& what) : std::runtime_error(printable(what)) {}
};

}  // namespace shadelab
