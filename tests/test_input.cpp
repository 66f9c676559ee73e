// Inputs that try to hurt: special files, oversized files, keys nested past the parser's stack,
// and mesh files that crash, hang or exhaust the importer. Each is refused with exit 2 and one
// located line — shadelab's own, never a bare exception name — and nothing is written.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

#include <fmt/format.h>

#include "base/input.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"
#include "util.h"

namespace shadelab {
namespace {

// Runs `render SCENE -o DIR/out.png -q` and checks what every refused input must give.
test::CliResult render_refused(const test::TempDir& dir, const std::string& scene,
                               const std::string& prefix = "") {
  const auto out = dir / "out.png";
  const test::CliResult r =
      test::run_cli(fmt::format("render {} -o {} -q", scene, out.string()), prefix);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("shadelab: error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  return r;
}

std::string mesh_scene(const std::string& mesh) {
  return fmt::format("[[objects]]\nmesh = \"{}\"\n", mesh);
}

TEST(Input, DevZeroAsSceneOrMeshIsRefusedAtOnce) {
  test::TempDir dir;
  EXPECT_EQ(render_refused(dir, "/dev/zero").err,
            "shadelab: error: /dev/zero: is not a regular file (a device, FIFO or socket); "
            "shadelab reads only regular files\n");
  const auto scene = dir.write("s.toml", mesh_scene("/dev/zero"));
  EXPECT_EQ(render_refused(dir, scene.string()).err,
            fmt::format("shadelab: error: {}:2:8: objects[0].mesh: /dev/zero: is not a regular "
                        "file (a device, FIFO or socket); shadelab reads only regular files\n",
                        scene.string()));
}

TEST(Input, FifoAsSceneOrMeshDoesNotBlock) {
  test::TempDir dir;
  ASSERT_EQ(::mkfifo((dir / "fifo.toml").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((dir / "fifo.obj").c_str(), 0600), 0);
  // Were either opened for reading, the render would wait for a writer for ever.
  EXPECT_NE(render_refused(dir, (dir / "fifo.toml").string()).err.find("is not a regular file"),
            std::string::npos);
  const auto scene = dir.write("s.toml", mesh_scene("fifo.obj"));
  EXPECT_NE(render_refused(dir, scene.string()).err.find("fifo.obj: is not a regular file"),
            std::string::npos);
}

TEST(Input, FilesOverTheSizeLimitsAreRefusedUnread) {
  test::TempDir dir;
  // Sparse files: the size is what is checked, so nothing is read or written for real.
  std::filesystem::resize_file(dir.write("big.toml", ""), kMaxSceneBytes + 1);
  EXPECT_EQ(render_refused(dir, (dir / "big.toml").string()).err,
            fmt::format("shadelab: error: {}: 64 MiB is larger than the 64 MiB a scene may be\n",
                        (dir / "big.toml").string()));
  std::filesystem::resize_file(dir.write("big.off", ""), kMaxMeshBytes + (std::uint64_t(1) << 29));
  const auto scene = dir.write("s.toml", mesh_scene("big.off"));
  EXPECT_NE(render_refused(dir, scene.string())
                .err.find("big.off: 4.5 GiB is larger than the 4 GiB a mesh may be"),
            std::string::npos);
}

TEST(Input, KeysNestedDeeperThanTheLimitAreRefusedBeforeParsing) {
  test::TempDir dir;
  std::string dotted = "a", header = "[a";
  for (int i = 0; i < 50000; ++i) dotted += ".a", header += ".a";
  EXPECT_EQ(render_refused(dir, dir.write("d.toml", dotted + " = 1\n").string()).err,
            fmt::format("shadelab: error: {}:1:2: a key nested more than 64 levels deep\n",
                        (dir / "d.toml").string()));
  EXPECT_EQ(render_refused(dir, dir.write("h.toml", header + "]\n").string()).err,
            fmt::format("shadelab: error: {}:1:3: a key nested more than 64 levels deep\n",
                        (dir / "h.toml").string()));
  // Quoted parts count as parts; dots inside strings and comments do not.
  std::string quoted = "a";
  for (int i = 0; i < 100; ++i) quoted += ".\"q\"";
  EXPECT_THROW(check_toml_key_depth(quoted + " = 1\n", "q.toml"), InputError);
  EXPECT_NO_THROW(check_toml_key_depth("x = \"" + std::string(500, '.') + "\"  # " +
                                           std::string(500, '.') +
                                           "\n"
                                           "y = '''\n" +
                                           std::string(500, '.') + "\n'''\nz = [1.5, 2.5, 3.5]\n",
                                       "ok.toml"));
  // At the limit, the key reaches toml++ and the scene's own checks.
  std::string deepest = "a";
  for (int i = 0; i < 64; ++i) deepest += ".a";
  EXPECT_NE(render_refused(dir, dir.write("k.toml", deepest + " = 1\n").string())
                .err.find("unknown key 'a'"),
            std::string::npos);
}

TEST(Input, ControlCharactersInAParserMessageStayOnOneLine) {
  test::TempDir dir;
  // toml++ quotes the character it saw: here a newline (found by tests/fuzz/fuzz_scene).
  const test::CliResult r =
      render_refused(dir, dir.write("n.toml", "[camera]\nfov_y  = [n\n").string());
  EXPECT_NE(r.err.find("\\n"), std::string::npos) << r.err;
  // A string value quoted back in a message (found by fuzz_scene too).
  const test::CliResult q =
      render_refused(dir, dir.write("q.toml", "[[lights]]\ntype = \"poi\\nt\"\n").string());
  EXPECT_NE(q.err.find("not 'poi\\nt'"), std::string::npos) << q.err;
}

TEST(Input, NonFiniteNumbersAreExitTwo) {
  test::TempDir dir;
  EXPECT_EQ(render_refused(dir, dir.write("n.toml", "[camera]\nfov_y = nan\n").string()).err,
            fmt::format("shadelab: error: {}:2:9: camera.fov_y must be a finite number\n",
                        (dir / "n.toml").string()));
  EXPECT_NE(
      render_refused(dir, dir.write("i.toml", "[[lights]]\nintensity = [1, inf, 1]\n").string())
          .err.find("lights[0].intensity must hold finite numbers"),
      std::string::npos);
  for (const char* flag : {"--fail nan", "--fail inf", "--failpercent nan", "--fail -1"}) {
    const test::CliResult r = test::run_cli(fmt::format("compare -q {}", flag));
    EXPECT_EQ(r.exit_code, 2) << flag;
    EXPECT_EQ(r.err.find("1.79769"), std::string::npos) << r.err;  // no DBL_MAX in a bound
    EXPECT_NE(r.err.find("must be a finite number"), std::string::npos) << r.err;
  }
  EXPECT_EQ(test::run_cli("compare -q --fail -1").err,
            "shadelab: error: --fail: must be a finite number ≥ 0, not '-1' (see shadelab "
            "--help)\n");
}

TEST(Input, ShapesTogetherMayNotExceedTheScenesBudget) {
  test::TempDir dir;
  std::string scene;
  for (int i = 0; i < 3; ++i)  // 2 · 4096 · 2999 ≈ 2.5·10⁷ triangles each
    scene += "[[objects]]\nshape = \"sphere\"\nstacks = 3000\nslices = 4096\n";
  // Refused before any sphere is generated: the budget covers the whole scene first.
  EXPECT_EQ(render_refused(dir, dir.write("s.toml", scene).string()).err,
            fmt::format("shadelab: error: {}:12:10: objects[2].slices brings the scene's shapes "
                        "to 7.37e+07 triangles, more than the 6.71e+07 a scene may generate\n",
                        (dir / "s.toml").string()));
}

TEST(Input, AShapeAtItsDefaultResolutionOverTheBudgetIsLocatedAtItsTable) {
  // Found by the scene fuzzer: the plane's subdivisions left at their default charged the budget
  // past its limit, and the error looked up a key the table did not have (a null dereference).
  const std::string scene =
      "[[objects]]\nshape = \"teapot\"\ntessellation = 32\n"
      "[[objects]]\nshape = \"sphere\"\n";  // stacks and slices at their defaults
  try {
    parse_scene(scene, "s.toml", ".", SceneLimits{2.0 * 32 * 32 * 32 + 100, nullptr});
    ADD_FAILURE() << "the scene was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "s.toml:4:1: objects[1].stacks brings the scene's shapes to 6.95e+04 triangles, "
              "more than the 6.56e+04 a scene may generate");
  }
}

// A stand-in importer: a shell script, named by SHADELAB_IMPORTER for one load_mesh call.
class FakeImporter {
 public:
  FakeImporter(const test::TempDir& dir, const std::string& body) : path_(dir / "importer.sh") {
    std::ofstream(path_) << "#!/bin/sh\n" << body << "\n";
    std::filesystem::permissions(path_, std::filesystem::perms::owner_all);
    ::setenv("SHADELAB_IMPORTER", path_.c_str(), 1);
  }
  ~FakeImporter() { ::unsetenv("SHADELAB_IMPORTER"); }

 private:
  std::filesystem::path path_;
};

TEST(Import, ACrashingImporterIsALocatedError) {
  test::TempDir dir;
  const auto mesh = dir.write("m.stl", "solid\n");
  FakeImporter fake(dir, "kill -SEGV $$");
  EXPECT_EQ(test::mesh_error(mesh),
            mesh.string() + ": the mesh importer crashed (signal 11, SIGSEGV)");
}

TEST(Import, AHangingImporterIsStoppedAtItsLimit) {
  test::TempDir dir;
  const auto mesh = dir.write("m.stl", "solid\n");
  FakeImporter fake(dir, "exec sleep 600");
  ::setenv("SHADELAB_IMPORT_TIMEOUT", "1", 1);
  const std::string error = test::mesh_error(mesh);
  ::unsetenv("SHADELAB_IMPORT_TIMEOUT");
  EXPECT_EQ(error, mesh.string() + ": the mesh importer gave up after 1 s");
}

// A 171-byte ASCII PLY on which Assimp 5.2 looped for ever (found by mutating a valid file):
// shadelab's own PLY reader refuses it at once, naming the header line that is garbled.
TEST(Import, AFileThatHungAssimpIsRefusedAtOnce) {
  test::TempDir dir;
  std::filesystem::copy(test::source_dir() / "tests/data/assimp-hang.ply", dir / "hang.ply");
  const auto scene = dir.write("s.toml", mesh_scene("hang.ply"));
  EXPECT_EQ(render_refused(dir, scene.string(), "SHADELAB_IMPORT_TIMEOUT=1").err,
            fmt::format("shadelab: error: {}:2:8: objects[0].mesh: {}:4: expected 'property TYPE "
                        "NAME' or 'property list COUNT_TYPE TYPE NAME'\n",
                        scene.string(), (dir / "hang.ply").string()));
}

TEST(Import, AGarbledReplyIsALocatedError) {
  test::TempDir dir;
  const auto mesh = dir.write("m.stl", "solid\n");
  FakeImporter fake(dir, "printf 'SLMESH1\\n\\0\\0\\0\\0\\377\\377\\377\\377'");
  EXPECT_EQ(test::mesh_error(mesh),
            mesh.string() + ": the mesh importer's reply is malformed (it ends early)");
}

TEST(Import, AMissingImporterIsARunError) {
  test::TempDir dir;
  const auto mesh = dir.write("m.stl", "solid\n");
  ::setenv("SHADELAB_IMPORTER", (dir / "nonexistent").c_str(), 1);
  EXPECT_THROW(load_mesh(mesh), RunError);
  ::unsetenv("SHADELAB_IMPORTER");
}

// A PLY face whose list claims 2³⁰ indices made Assimp allocate 8.5 GB for 13 s and fail with
// the text "std::bad_alloc"; shadelab's own PLY reader checks the list against the file first.
TEST(Import, APlyAllocationStormIsRefusedBeforeAllocating) {
  test::TempDir dir;
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float "
      "y\nproperty float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  ply.append(reinterpret_cast<const char*>(v), sizeof v);
  const std::uint32_t count = 1u << 30;
  const std::int32_t idx[3] = {0, 1, 2};
  ply.append(reinterpret_cast<const char*>(&count), 4);
  ply.append(reinterpret_cast<const char*>(idx), sizeof idx);
  const auto mesh = dir.write("storm.ply", ply);
  EXPECT_EQ(test::mesh_error(mesh),
            mesh.string() + ": face 0: 1073741824 vertices (a face needs 3 to 65536)");
}

// An importer that grows past its memory limit is stopped by the parent's watch on its
// resident size (the real importer also runs under an address-space limit of that size).
TEST(Import, AnImporterGrowingPastItsMemoryLimitIsStopped) {
  test::TempDir dir;
  const auto mesh = dir.write("m.stl", "solid\n");
  FakeImporter fake(dir,
                    "exec /usr/bin/python3 -c 'import time; b = bytearray(400 << 20); "
                    "time.sleep(60)'");
  const std::string error = test::mesh_error(mesh);
  EXPECT_EQ(error.rfind(mesh.string() + ": the mesh importer ", 0), 0u) << error;
  EXPECT_NE(error.find("256 MiB"), std::string::npos) << error;
}

TEST(Import, ObjLineContinuationsAreAccepted) {
  test::TempDir dir;
  const Mesh m = load_mesh(
      dir.write("c.obj", "v 0 0 0\nv 1 0 \\\n  0\nv 1 1 0\nv 0 1 0\nf 1 2 \\\n3\nf 1 3 4\n"));
  ASSERT_EQ(m.triangles.size(), 2u);
  ASSERT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.positions[1], glm::vec3(1, 0, 0));
  // Still located: an index out of range on a continued line names the line it starts on.
  EXPECT_EQ(test::mesh_error(dir.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 \\\n 2 7\n")),
            (dir / "bad.obj").string() +
                ":5: face 0: index 7 out of range (the mesh has 3 "
                "vertices)");
}

TEST(Import, BinaryStlWhoseHeaderSaysSolidIsAccepted) {
  test::TempDir dir;
  std::string stl = "solid but binary";
  stl.resize(80, ' ');
  const std::uint32_t n = 1;
  stl.append(reinterpret_cast<const char*>(&n), 4);
  const float f[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0};
  stl.append(reinterpret_cast<const char*>(f), sizeof f);
  stl.append(2, '\0');
  const Mesh m = load_mesh(dir.write("b.stl", stl));
  EXPECT_EQ(m.triangles.size(), 1u);
}

TEST(Import, PlyWhoseCommentNamesEndHeaderIsAccepted) {
  test::TempDir dir;
  const Mesh m = load_mesh(
      dir.write("c.ply",
                "ply\nformat ascii 1.0\ncomment the header ends at end_header\nelement vertex "
                "3\nproperty float x\nproperty float y\nproperty float z\nelement face "
                "1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 "
                "1 2\n"));
  EXPECT_EQ(m.triangles.size(), 1u);
}

}  // namespace
}  // namespace shadelab
