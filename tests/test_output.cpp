// Output that is never half-written: every failure of a write — a full disk, `ulimit -f`, a
// signal or an out-of-memory mid-write, an output path that cannot take a file — leaves the old
// file byte for byte and no other file, with a one-line message and a documented exit code.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include "image/output.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "util.h"

namespace shadelab {
namespace {

const char* kOld = "the old file's bytes";

// A tmpfs of `kib` KiB mounted on a fresh directory (root only), holding one file `old` with
// kOld in it; unmounted by the destructor.
class SmallFileSystem {
 public:
  SmallFileSystem(int kib, const std::string& old, bool read_only = false)
      : mount_point_(dir_ / "fs") {
    std::filesystem::create_directory(mount_point_);
    const std::string options = fmt::format("size={}k", kib);
    mounted_ = ::mount("tmpfs", mount_point_.c_str(), "tmpfs", 0, options.c_str()) == 0;
    if (mounted_) std::ofstream(mount_point_ / old, std::ios::binary) << kOld;
    if (mounted_ && read_only)
      mounted_ = ::mount("tmpfs", mount_point_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY,
                         options.c_str()) == 0;
  }
  ~SmallFileSystem() {
    if (mounted_) ::umount2(mount_point_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  std::filesystem::path operator/(const std::string& name) const { return mount_point_ / name; }
  const std::filesystem::path& path() const { return mount_point_; }

 private:
  test::TempDir dir_;
  std::filesystem::path mount_point_;
  bool mounted_ = false;
};

#define SKIP_UNLESS_MOUNTED(fs) \
  if (!(fs).mounted()) GTEST_SKIP() << "needs root to mount a tmpfs (as CI runs)"

class FullDisk : public ::testing::TestWithParam<std::string> {};

TEST_P(FullDisk, EveryFormatReportsTheErrorAndKeepsTheOldFile) {
  SmallFileSystem fs(32, "old." + GetParam());  // room for the old file, not for 640×480
  SKIP_UNLESS_MOUNTED(fs);
  const auto target = fs / ("old." + GetParam());
  const test::CliResult r =
      test::run_cli(fmt::format("render -q -o {} --width 640 --height 480", target.string()));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err, fmt::format("shadelab: error: {}: cannot be written: No space left on device\n",
                               target.string()));
  EXPECT_EQ(test::read_bytes(target), kOld);
  EXPECT_EQ(test::directory_listing(fs.path()), std::vector<std::string>{target.filename()});
}

INSTANTIATE_TEST_SUITE_P(Output, FullDisk, ::testing::Values("png", "jpg", "tif", "exr"));

// A sweep whose plots do not fit: exit 3 with the reason, and nothing of it written (it said
// "matplotlib is missing" and exited 0, with its CSV and JSON but no plots).
TEST(Output, ASweepOnAFullDiskIsExitThreeAndWritesNothing) {
  SmallFileSystem fs(64, "old.txt");  // room for the CSV and JSON, not for the plots
  SKIP_UNLESS_MOUNTED(fs);
  const auto out = fs / "sweep";
  const test::CliResult r = test::run_cli(fmt::format(
      "sweep {} --tessellation 4 --shading flat --core raycast --spp 1 --repeat 1 "
      "--reference-spp 1 --width 320 --height 240 -q -o {}",
      (test::source_dir() / "scenes" / "sphere.toml").string(), out.string()));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err.rfind("shadelab: error: sweep: the plots could not be made (plot_sweep.py: ", 0),
            0u)
      << r.err;
  EXPECT_NE(r.err.find("No space left on device)"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
  EXPECT_EQ(test::directory_listing(out), std::vector<std::string>{});
  EXPECT_EQ(test::read_bytes(fs / "old.txt"), kOld);
}

TEST(Output, WritePastTheFileSizeLimitIsExitThree) {
  test::TempDir dir;
  const auto target = dir.write("old.png", kOld);
  // ulimit -f counts 1024-byte blocks: 8 KiB cannot take a 640×480 image.
  const test::CliResult r = test::run_cli(
      fmt::format("render -q -o {} --width 640 --height 480", target.string()), "ulimit -f 8;");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err, fmt::format("shadelab: error: {}: cannot be written: File too large\n",
                               target.string()));
  EXPECT_EQ(test::read_bytes(target), kOld);
  EXPECT_EQ(test::directory_listing(dir.path()), std::vector<std::string>{"old.png"});
}

TEST(Output, OutOfMemoryMidWriteRemovesTheTemporary) {
  test::TempDir dir;
  const auto target = dir.write("old.png", kOld), stats = dir.write("old.json", kOld);
  const test::CliResult r =
      test::run_cli(fmt::format("render -q -o {} --stats {} --width 64 --height 64",
                                target.string(), stats.string()),
                    "SHADELAB_FAULT=oom-write");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err, "shadelab: error: out of memory\n");
  EXPECT_EQ(test::read_bytes(target), kOld);
  EXPECT_EQ(test::read_bytes(stats), kOld);
  EXPECT_EQ(test::directory_listing(dir.path()), (std::vector<std::string>{"old.json", "old.png"}));
}

// Starts `shadelab render` stalled mid-write (SHADELAB_FAULT=stall-write), sends `sig` once its
// temporary file holds the first bytes, and returns the wait status.
int signal_mid_write(const test::TempDir& dir, const std::filesystem::path& target, int sig) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setenv("SHADELAB_FAULT", "stall-write", 1);
    const std::string out = target.string();
    const std::string exe = test::shadelab_exe();
    ::execl(exe.c_str(), exe.c_str(), "render", "-q", "-o", out.c_str(), "--width", "400",
            "--height", "300", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  bool seen = false;
  for (int i = 0; i < 600 && !seen; ++i) {  // up to 60 s for the frame and the first bytes
    for (const std::string& name : test::directory_listing(dir.path()))
      if (name.find(".tmp.") != std::string::npos && std::filesystem::file_size(dir / name) > 0)
        seen = true;
    if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(seen) << "no temporary file appeared";
  ::kill(pid, sig);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

class SignalMidWrite : public ::testing::TestWithParam<int> {};

TEST_P(SignalMidWrite, RemovesTheTemporaryAndDiesOfTheSignal) {
  test::TempDir dir;
  const auto target = dir.write("old.png", kOld);
  const int status = signal_mid_write(dir, target, GetParam());
  ASSERT_TRUE(WIFSIGNALED(status)) << "status " << status;
  EXPECT_EQ(WTERMSIG(status), GetParam());  // a shell reports 128 + N
  EXPECT_EQ(test::read_bytes(target), kOld);
  EXPECT_EQ(test::directory_listing(dir.path()), std::vector<std::string>{"old.png"});
}

INSTANTIATE_TEST_SUITE_P(Output, SignalMidWrite, ::testing::Values(SIGTERM, SIGINT, SIGHUP));

struct BadPath {
  const char* what;
  std::string flags;  // with {d} for the directory
  std::string message;
};

void PrintTo(const BadPath& b, std::ostream* os) {
  *os << b.what;
}

class UnwritablePath : public ::testing::TestWithParam<BadPath> {};

// Refused before any work: exit 2, the old image untouched, nothing else written.
TEST_P(UnwritablePath, IsExitTwoBeforeRendering) {
  test::TempDir dir;
  dir.write("old.png", kOld);
  std::filesystem::create_directory(dir / "adir");
  dir.write("afile", kOld);
  const BadPath& c = GetParam();
  const std::string flags = fmt::format(fmt::runtime(c.flags), fmt::arg("d", dir.path().string()));
  const test::CliResult r = test::run_cli("render -q " + flags);
  EXPECT_EQ(r.exit_code, 2) << c.what << ": " << r.err;
  EXPECT_EQ(r.err, "shadelab: error: " +
                       fmt::format(fmt::runtime(c.message), fmt::arg("d", dir.path().string())) +
                       "\n");
  EXPECT_EQ(r.err.find("Success"), std::string::npos);
  EXPECT_EQ(test::read_bytes(dir / "old.png"), kOld);
  EXPECT_EQ(test::directory_listing(dir.path()),
            (std::vector<std::string>{"adir", "afile", "old.png"}));
}

INSTANTIATE_TEST_SUITE_P(
    Output, UnwritablePath,
    ::testing::Values(
        BadPath{"stats is a directory", "-o {d}/old.png --stats {d}/adir",
                "--stats {d}/adir: is a directory"},
        BadPath{"stats parent missing", "-o {d}/old.png --stats {d}/nodir/s.json",
                "--stats {d}/nodir/s.json: directory '{d}/nodir' does not exist"},
        BadPath{"stats parent is a file", "-o {d}/old.png --stats {d}/afile/s.json",
                "--stats {d}/afile/s.json: '{d}/afile' is not a directory"},
        BadPath{"stats is a device", "-o {d}/old.png --stats /dev/null",
                "--stats /dev/null: is not a regular file (a device, FIFO or socket); shadelab "
                "writes only regular files"},
        BadPath{"image is a directory", "-o {d}/adir.png/",
                "-o {d}/adir.png/: the output needs an extension (.png, .exr, .tif, .jpg)"},
        BadPath{"image names a directory", "-o {d}/adir --stats {d}/s.json",
                "-o {d}/adir: the output needs an extension (.png, .exr, .tif, .jpg)"},
        BadPath{"image and stats are one file", "-o {d}/old.png --stats {d}/old.png",
                "-o {d}/old.png and --stats {d}/old.png name the same file"},
        // Spelled apart, one file (issue 20): the JSON would have replaced the image.
        BadPath{"stats is the image spelled with a dot", "-o {d}/new.png --stats {d}/./new.png",
                "-o {d}/new.png and --stats {d}/./new.png name the same file"},
        BadPath{"stats is the image through dot-dot",
                "-o {d}/new.png --stats {d}/adir/../new.png",
                "-o {d}/new.png and --stats {d}/adir/../new.png name the same file"},
        BadPath{"stats is a frame of the sequence",
                "-o {d}/f_%d.png --frames 0:0 --stats {d}/./f_0.png",
                "--stats {d}/./f_0.png names frame 0's file (-o {d}/f_%d.png)"},
        BadPath{"a still with a frame field into a missing folder", "-o {d}/nodir/x_%d.png",
                "-o {d}/nodir/x_%d.png: a frame number in the name of a still; name the one "
                "file, or render frames with --frames"},
        BadPath{"a still with a frame field", "-o {d}/x_%d.png",
                "-o {d}/x_%d.png: a frame number in the name of a still; name the one file, or "
                "render frames with --frames"}),
    [](const ::testing::TestParamInfo<BadPath>& info) {
      return test::param_name(info.param.what);
    });

TEST(Output, ImageThatIsADirectoryIsRefused) {
  test::TempDir dir;
  std::filesystem::create_directory(dir / "x.png");
  const test::CliResult r =
      test::run_cli(fmt::format("render -q -o {}/x.png", dir.path().string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err,
            fmt::format("shadelab: error: -o {}/x.png: is a directory\n", dir.path().string()));
  EXPECT_TRUE(std::filesystem::is_empty(dir / "x.png"));
}

TEST(Output, ReadOnlyDirectoryIsRefusedBeforeRendering) {
  SmallFileSystem fs(64, "old.png", true);  // read-only even to root
  SKIP_UNLESS_MOUNTED(fs);
  const test::CliResult r =
      test::run_cli(fmt::format("render -q -o {}", (fs / "old.png").string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, fmt::format("shadelab: error: -o {}: cannot be written: Read-only file system\n",
                               (fs / "old.png").string()));
  EXPECT_EQ(test::read_bytes(fs / "old.png"), kOld);
}

TEST(Output, CompareAndSweepOutputsAreCheckedFirst) {
  test::TempDir dir;
  dir.write("afile", kOld);
  const std::string d = dir.path().string();
  test::CliResult r = test::run_cli(fmt::format("compare -q --stats {}/nodir/c.json", d));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, fmt::format("shadelab: error: --stats {0}/nodir/c.json: directory "
                               "'{0}/nodir' does not exist\n",
                               d));
  r = test::run_cli(fmt::format("compare -q -o {0}/d.png --stats {0}/./d.png", d));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, fmt::format("shadelab: error: -o {0}/d.png and --stats {0}/./d.png name the "
                               "same file\n",
                               d));
  r = test::run_cli(fmt::format("compare -q -o {}/afile/diff.png", d));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, fmt::format("shadelab: error: -o {0}/afile/diff.png: '{0}/afile' is not a "
                               "directory\n",
                               d));
  r = test::run_cli(fmt::format("sweep {} -q -o {}/afile",
                                (test::source_dir() / "scenes/sphere.toml").string(), d));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, fmt::format("shadelab: error: -o {}/afile: is not a directory\n", d));
  EXPECT_EQ(test::directory_listing(dir.path()), std::vector<std::string>{"afile"});
}

// The image and its stats are committed together: when the second cannot be written, the first
// is not replaced either.
TEST(Output, FilesWrittenTogetherAreReplacedTogether) {
  SmallFileSystem fs(64, "old.png");
  SKIP_UNLESS_MOUNTED(fs);
  std::ofstream(fs / "old.json", std::ios::binary) << kOld;
  OutputFile image((fs / "old.png").string()), stats((fs / "old.json").string());
  const std::string small = "new image", large(256 * 1024, 'x');  // larger than the file system
  image.write(small);
  EXPECT_THROW(
      {
        stats.write(large);
        commit_together({&image, &stats});
      },
      RunError);
  EXPECT_EQ(test::read_bytes(fs / "old.png"), kOld);
  EXPECT_EQ(test::read_bytes(fs / "old.json"), kOld);
}

TEST(Output, TemporaryIsRemovedWhenNotCommitted) {
  test::TempDir dir;
  {
    OutputFile f((dir / "x.json").string());
    f.write("partial");
    EXPECT_TRUE(std::filesystem::exists(f.temporary()));
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

// Identical renders give identical bytes in every format: no time stamp, unless asked for.
TEST(Output, SameRenderSameBytesInEveryFormat) {
  test::TempDir dir;
  for (const char* ext : {"png", "jpg", "tif", "exr"}) {
    const auto a = dir / fmt::format("a.{}", ext), b = dir / fmt::format("b.{}", ext);
    ASSERT_EQ(
        test::run_cli(fmt::format("render -q -o {} --width 32 --height 24", a.string())).exit_code,
        0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // a time stamp would change
    ASSERT_EQ(
        test::run_cli(fmt::format("render -q -o {} --width 32 --height 24", b.string())).exit_code,
        0);
    EXPECT_EQ(test::read_bytes(a), test::read_bytes(b)) << ext;
  }
}

TEST(Output, SourceDateEpochSetsTheTimeStamp) {
  test::TempDir dir;
  const auto path = dir / "t.tif";
  ASSERT_EQ(test::run_cli(fmt::format("render -q -o {} --width 8 --height 8", path.string()),
                          "SOURCE_DATE_EPOCH=86400")
                .exit_code,
            0);
  auto in = OIIO::ImageInput::open(path.string());
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().get_string_attribute("DateTime"), "1970:01:02 00:00:00");
}

}  // namespace
}  // namespace shadelab
