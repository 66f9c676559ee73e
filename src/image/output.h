// Files shadelab writes: checked before any work, written whole to a temporary file beside the
// target, flushed to the disk, and only then renamed into place — several together when they
// belong to one run (an image and its stats). A failure at any step leaves the old file as it
// was and no temporary behind: the destructor removes it, and so does a fatal signal.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace shadelab {

// Throws InputError (exit 2) unless `path` can take a new file: its directory exists and is a
// directory that lets us create files (probed by creating and removing a temporary), and the
// path itself is not a directory, a device, a FIFO or a socket. `flag` names the option in the
// message ("--stats out/s.json: …"); empty for none.
void check_output_file(const std::string& path, const std::string& flag = "");

class OutputFile {
 public:
  // Creates the temporary file (`dir/.name.tmp.PID.N.ext`, kept on the same file system so that
  // the rename is atomic). Throws RunError with the errno reason.
  explicit OutputFile(std::string path);
  ~OutputFile();  // removes the temporary unless committed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Appends bytes; every write is checked (a full disk, `ulimit -f`: RunError naming errno).
  void write(std::string_view bytes);
  // fsync and close: the data is on the disk, or RunError. (Something else may have written the
  // temporary by name in between, as OpenImageIO's TIFF writer does.)
  void finish();
  // Renames the finished temporary over the target. RunError on failure.
  void commit();

  const std::string& path() const { return path_; }
  const std::string& temporary() const { return tmp_; }

 private:
  std::string path_, tmp_;
  int fd_ = -1;
  int slot_ = -1;  // in the signal handler's list of temporaries
  bool committed_ = false;
  bool wrote_ = false;
};

// Finishes every file, then renames them all: none replaces its target unless every one was
// written whole.
void commit_together(const std::vector<OutputFile*>& files);

// Writes `bytes` to `path` through a temporary file and a rename. Throws RunError.
void write_file_atomically(const std::string& path, std::string_view bytes);

// Installs handlers for SIGINT, SIGTERM, SIGHUP, SIGQUIT and SIGPIPE (those whose handling is
// still the default: a signal ignored or handled by the program, as Python handles SIGINT, is
// left as it is) that remove every temporary file still open and re-raise the signal (so the
// exit status is 128 + N), and ignores
// SIGXFSZ so that a write past `ulimit -f` fails with EFBIG and is reported like a full disk.
// Idempotent; OutputFile calls it too.
void install_signal_cleanup();

// The text of errno `e` ("No space left on device").
std::string errno_text(int e);

}  // namespace shadelab
