// Several processes (src/cli/ranks.h): `mpirun -n R shadelab render` gives the single process's
// bytes, for a still (the tiles shared) and for a sequence (the frames shared). Each test sets
// OpenMPI's run-as-root variables for its own mpirun only.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include <sys/wait.h>
#include <unistd.h>
#include <filesystem>

#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "util.h"

namespace shadelab {
namespace {

// Whether the program was built with MPI and mpirun is there to start it.
// The dynamic section of an ELF file (readelf -d): the libraries it needs.
std::string needed_libraries(const std::string& file) {
  FILE* pipe = ::popen(fmt::format("readelf -d {}", file).c_str(), "r");
  if (!pipe) return "";
  std::string needed;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) needed.append(buffer, n);
  ::pclose(pipe);
  return needed;
}

// The program's MPI module (libshadelab-mpi.so, beside it in the build tree).
std::filesystem::path mpi_module() {
  return std::filesystem::path(test::shadelab_exe()).parent_path() / "libshadelab-mpi.so";
}

// Whether the program was built with MPI (its module there, linked with OpenMPI) and mpirun is
// on the PATH.
bool have_mpi() {
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) return false;
  return std::filesystem::exists(mpi_module()) &&
         needed_libraries(mpi_module().string()).find("libmpi") != std::string::npos;
}

// `shadelab ARGS` under mpirun with `ranks` processes (more than the cores: oversubscribed).
test::CliResult under_mpirun(int ranks, const std::string& args) {
  test::TempDir dir;
  const auto out = dir / "stdout", err = dir / "stderr";
  const std::string cmd = fmt::format(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 exec mpirun --oversubscribe "
      "-n {} {} {} >{} 2>{} </dev/null",
      ranks, test::shadelab_exe(), args, out.string(), err.string());
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return {code, test::read_bytes(out), test::read_bytes(err)};
}

// Two ranks that read different arguments (mpirun's MPMD form, "-n 1 A : -n 1 B"): as ranks on
// nodes whose copies of the files differ. A hang would fail at the timeout, not block the suite.
test::CliResult two_ranks(const std::string& args0, const std::string& args1) {
  test::TempDir dir;
  const auto out = dir / "stdout", err = dir / "stderr";
  const std::string cmd = fmt::format(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 exec timeout 120 mpirun "
      "--oversubscribe -n 1 {0} {1} : -n 1 {0} {2} >{3} 2>{4} </dev/null",
      test::shadelab_exe(), args0, args1, out.string(), err.string());
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return {code, test::read_bytes(out), test::read_bytes(err)};
}

// shadelab's own error lines in what mpirun printed.
std::vector<std::string> error_lines(const std::string& err) {
  std::vector<std::string> lines;
  for (std::size_t at = 0; (at = err.find("shadelab: error: ", at)) != std::string::npos; ++at)
    lines.push_back(err.substr(at, err.find('\n', at) - at));
  return lines;
}

// The bunny and the teapot, 4 samples a pixel; `mesh` for the bunny's file.
std::filesystem::path bunny_and_teapot(const test::TempDir& dir,
                                       const std::string& mesh = (test::source_dir() /
                                                                  "scenes/models/bunny.off")
                                                                     .string()) {
  return dir.write(
      "s.toml", fmt::format("[camera]\neye = [0.5, 1.2, 4]\n[image]\nwidth = 200\nheight = 120\n"
                            "[render]\nspp = 4\n[[lights]]\nposition = [-2, 3, 4]\n[[objects]]\n"
                            "mesh = \"{}\"\nscale = 6\ntranslate = [-0.8, -0.4, 0]\n[[objects]]\n"
                            "shape = \"teapot\"\nscale = 0.4\ntranslate = [0.8, -0.3, 0]\n",
                            mesh));
}

// Each core: the same bytes from 1, 2 and 3 ranks sharing the tiles.
TEST(Mpi, AStillFromSeveralRanksIsTheSingleProcessesBytes) {
  if (!have_mpi()) GTEST_SKIP() << "built without MPI, or no mpirun";
  test::TempDir dir;
  const auto scene = bunny_and_teapot(dir);
  for (const char* core : {"raycast", "scanline"}) {
    const auto one = dir / fmt::format("{}-1.png", core);
    ASSERT_EQ(test::run_cli(fmt::format("render {} --core {} -q -o {}", scene.string(), core,
                                        one.string()))
                  .exit_code,
              0);
    for (int ranks : {2, 3}) {
      const auto many = dir / fmt::format("{}-{}.png", core, ranks);
      const test::CliResult r = under_mpirun(
          ranks, fmt::format("render {} --core {} -q -o {}", scene.string(), core, many.string()));
      ASSERT_EQ(r.exit_code, 0) << r.err;
      EXPECT_EQ(test::read_bytes(many), test::read_bytes(one)) << core << ", " << ranks << " ranks";
    }
  }
}

// A morph's frames shared by two ranks: every frame written once, each the single process's.
TEST(Mpi, ASequenceFromTwoRanksIsTheSingleProcessesFrames) {
  if (!have_mpi()) GTEST_SKIP() << "built without MPI, or no mpirun";
  test::TempDir dir;
  const std::string scene = (test::source_dir() / "scenes/morph.toml").string();
  const std::string args = "--frames 3:10 --width 96 --height 54 -q";
  ASSERT_EQ(test::run_cli(fmt::format("render {} {} -o {}", scene, args,
                                      (dir / "one_%02d.png").string()))
                .exit_code,
            0);
  const auto stats = dir / "s.json";
  const test::CliResult r = under_mpirun(
      2, fmt::format("render {} {} -o {} --stats {}", scene, args, (dir / "two_%02d.png").string(),
                     stats.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (int f = 0; f < 14; ++f) {
    const bool asked = f >= 3 && f <= 10;
    EXPECT_EQ(std::filesystem::exists(dir / fmt::format("two_{:02d}.png", f)), asked) << f;
    if (asked) {
      EXPECT_EQ(test::read_bytes(dir / fmt::format("two_{:02d}.png", f)),
                test::read_bytes(dir / fmt::format("one_{:02d}.png", f)))
          << f;
    }
  }
  const nlohmann::json j = nlohmann::json::parse(test::read_bytes(stats));
  EXPECT_EQ(j.at("ranks"), 2);
  std::set<int> frames, ranks_seen;
  for (const auto& f : j.at("per_frame"))
    frames.insert(f.at("frame").get<int>()), ranks_seen.insert(f.at("rank").get<int>());
  EXPECT_EQ(frames, (std::set<int>{3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(ranks_seen, (std::set<int>{0, 1}));
}

// Data-parallel: each rank loads and renders its share of the objects (the bunny on one, the
// teapot on another, nothing on a third) and the samples are composited by depth: the single
// process's bytes, with either core.
TEST(Mpi, AStillWithItsObjectsSharedIsTheSingleProcessesBytes) {
  if (!have_mpi()) GTEST_SKIP() << "built without MPI, or no mpirun";
  test::TempDir dir;
  const auto scene = bunny_and_teapot(dir);
  for (const char* core : {"raycast", "scanline"}) {
    const auto one = dir / fmt::format("{}-1.png", core);
    const auto one_stats = dir / fmt::format("{}-1.json", core);
    ASSERT_EQ(test::run_cli(fmt::format("render {} --core {} -q -o {} --stats {}", scene.string(),
                                        core, one.string(), one_stats.string()))
                  .exit_code,
              0);
    const std::size_t triangles =
        nlohmann::json::parse(test::read_bytes(one_stats)).at("triangles").get<std::size_t>();
    for (int ranks : {2, 3}) {
      SCOPED_TRACE(fmt::format("{}, {} ranks", core, ranks));
      const auto many = dir / fmt::format("{}-{}.png", core, ranks);
      const auto stats = dir / fmt::format("{}-{}.json", core, ranks);
      const test::CliResult r =
          under_mpirun(ranks, fmt::format("render {} --core {} -q --distribute objects -o {} "
                                          "--stats {}",
                                          scene.string(), core, many.string(), stats.string()));
      ASSERT_EQ(r.exit_code, 0) << r.err;
      EXPECT_EQ(test::read_bytes(many), test::read_bytes(one));
      const nlohmann::json j = nlohmann::json::parse(test::read_bytes(stats));
      EXPECT_EQ(j.at("distribute"), "objects");
      EXPECT_EQ(j.at("triangles").get<std::size_t>(), triangles);
      ASSERT_EQ(j.at("ranks").size(), std::size_t(ranks));
      std::vector<std::size_t> per_rank;
      for (const auto& rank : j.at("ranks")) per_rank.push_back(rank.at("triangles"));
      // One object a rank, the heavier (the bunny) on rank 0; a third rank has none.
      EXPECT_GT(per_rank[0], per_rank[1]);
      EXPECT_GT(per_rank[1], 0u);
      EXPECT_EQ(per_rank[0] + per_rank[1], triangles);
      if (ranks == 3) {
        EXPECT_EQ(per_rank[2], 0u);
      }
    }
  }
}

// A file only one rank loads is bad: every rank ends with its message, printed once, exit 2.
TEST(Mpi, AnErrorInOneRanksShareEndsEveryRankWithOneMessage) {
  if (!have_mpi()) GTEST_SKIP() << "built without MPI, or no mpirun";
  test::TempDir dir;
  const auto scene = bunny_and_teapot(dir, "missing.off");
  const auto out = dir / "out.png";
  const test::CliResult r = under_mpirun(
      2, fmt::format("render {} -q --distribute objects -o {}", scene.string(), out.string()));
  EXPECT_EQ(r.exit_code, 2);
  const std::string message =
      fmt::format("shadelab: error: rank 1: {}:11:8: objects[0].mesh: {}: no such file\n",
                  scene.string(), (dir / "missing.off").string());
  const std::size_t at = r.err.find(message);
  EXPECT_EQ(at, 0u) << r.err;
  EXPECT_EQ(r.err.find("shadelab: error:", at + 1), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

// A sweep's runs shared by 2 and 3 ranks: the same reference and the same errors as one process,
// one report, every row naming the rank and the host that timed it.
TEST(Mpi, ASweepFromSeveralRanksMeasuresWhatOneProcessDoes) {
  if (!have_mpi()) GTEST_SKIP() << "built without MPI, or no mpirun";
  test::TempDir dir;
  const std::string args = fmt::format(
      "sweep {} --width 64 --height 48 --tessellation 4 8 --spp 1 --repeat 1 "
      "--reference-spp 4 -q",
      (test::source_dir() / "scenes/sphere.toml").string());
  ASSERT_EQ(test::run_cli(fmt::format("{} -o {}", args, (dir / "one").string())).exit_code, 0);
  const nlohmann::json one = nlohmann::json::parse(test::read_bytes(dir / "one/sweep.json"));
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  for (int ranks : {2, 3}) {
    SCOPED_TRACE(fmt::format("{} ranks", ranks));
    const auto out = dir / fmt::format("ranks{}", ranks);
    const test::CliResult r = under_mpirun(ranks, fmt::format("{} -o {}", args, out.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::read_bytes(out / "reference.png"), test::read_bytes(dir / "one/reference.png"));
    const nlohmann::json many = nlohmann::json::parse(test::read_bytes(out / "sweep.json"));
    EXPECT_EQ(many.at("ranks"), ranks);
    ASSERT_EQ(many.at("runs").size(), one.at("runs").size());
    std::set<int> timed_by;
    for (std::size_t i = 0; i < one.at("runs").size(); ++i) {
      const nlohmann::json &a = one["runs"][i], &b = many["runs"][i];
      for (const char* key : {"tessellation", "shading", "core", "spp", "triangles", "all",
                              "interior"})
        EXPECT_EQ(a.at(key), b.at(key)) << i << " " << key;
      EXPECT_EQ(b.at("host"), host);
      // The spread of the timed frames crosses from the rank that timed them.
      EXPECT_LE(b.at("seconds_min").get<double>(), b.at("seconds").get<double>()) << i;
      EXPECT_GE(b.at("seconds_max").get<double>(), b.at("seconds").get<double>()) << i;
      EXPECT_GT(b.at("seconds_min").get<double>(), 0.0) << i;
      timed_by.insert(b.at("rank").get<int>());
    }
    for (int rank : timed_by) {
      EXPECT_GE(rank, 0);
      EXPECT_LT(rank, ranks);
    }
    const std::string csv = test::read_bytes(out / "sweep.csv");
    EXPECT_EQ(csv.substr(0, csv.find('\n')),
              "tessellation,shading,core,interp,spp,shadow_map,triangles,seconds,seconds_min,seconds_max,rmse,"
              "psnr,max,p99,rmse_interior,psnr_interior,max_interior,p99_interior,rank,host");
  }
}

// The same binary without mpirun is one process (no MPI is started).
TEST(Mpi, WithoutMpirunTheProgramRunsAlone) {
  test::TempDir dir;
  const test::CliResult r = test::run_cli(
      fmt::format("render -q --width 16 --height 16 -o {}", (dir / "a.png").string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  // Alone, it loads no MPI: OpenMPI is linked into the module, which only mpirun's processes load.
  EXPECT_EQ(needed_libraries(test::shadelab_exe()).find("libmpi"), std::string::npos);
}

// Under a launcher whose MPI module cannot be loaded (a program copied without the files beside
// it): one line, exit 3, no image — not a crash.
TEST(Mpi, AnMpiModuleThatCannotBeLoadedIsOneLineAndExitThree) {
  if (!std::filesystem::exists(mpi_module())) GTEST_SKIP() << "built without MPI";
  test::TempDir dir;
  const auto out = dir / "a.png";
  const test::CliResult r =
      test::run_cli(fmt::format("render -q --width 16 --height 16 -o {}", out.string()),
                    fmt::format("OMPI_COMM_WORLD_SIZE=1 OMPI_COMM_WORLD_RANK=0 SHADELAB_MPI={}",
                                (dir / "missing.so").string()));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err, fmt::format("shadelab: error: {0}: cannot be loaded: {0}: cannot open shared "
                               "object file: No such file or directory\n",
                               (dir / "missing.so").string()));
  EXPECT_FALSE(std::filesystem::exists(out));
}

// One rank whose copy of the scene is broken or missing (node-local paths, a half-synced share)
// ends every rank with its message, printed once, exit 2 — the others waited for it for ever in
// a reduction. The same for a shared still, --distribute objects, a sequence and a sweep.
TEST(Mpi, ARankThatCannotReadItsInputEndsEveryRank) {
  if (!have_mpi()) GTEST_SKIP() << "built without MPI, or no mpirun";
  test::TempDir dir;
  const auto good = bunny_and_teapot(dir);
  const auto bad = dir.write("bad.toml", "this is not = = toml\n");
  const std::string bad_message = fmt::format(
      "shadelab: error: rank 1: {}:1:6: Error while parsing key-value pair: expected '=', saw "
      "'i'",
      bad.string());
  const std::string morph = (test::source_dir() / "scenes/morph.toml").string();
  const std::string sphere = (test::source_dir() / "scenes/sphere.toml").string();
  struct Case {
    std::string what, good_args, bad_args, message;
  };
  const std::string out = (dir / "o.png").string(), frames = (dir / "f_%d.png").string();
  const std::vector<Case> cases = {
      {"a still, tiles shared", fmt::format("render {} -q -o {}", good.string(), out),
       fmt::format("render {} -q -o {}", bad.string(), out), bad_message},
      {"a missing scene", fmt::format("render {} -q -o {}", good.string(), out),
       fmt::format("render {} -q -o {}", (dir / "gone.toml").string(), out),
       fmt::format("shadelab: error: rank 1: {}: no such file", (dir / "gone.toml").string())},
      {"objects shared", fmt::format("render {} --distribute objects -q -o {}", good.string(), out),
       fmt::format("render {} --distribute objects -q -o {}", bad.string(), out), bad_message},
      {"a sequence", fmt::format("render {} --frames 0:3 --width 64 --height 36 -q -o {}", morph, frames),
       fmt::format("render {} --frames 0:3 -q -o {}", bad.string(), frames), bad_message},
      {"a sweep", fmt::format("sweep {} -q -o {}", sphere, (dir / "sweep").string()),
       fmt::format("sweep {} -q -o {}", bad.string(), (dir / "sweep").string()), bad_message},
      {"arguments", fmt::format("render {} -q -o {}", good.string(), out),
       fmt::format("render {} --bogus -q -o {}", good.string(), out),
       "shadelab: error: rank 1: render: unknown flag '--bogus' (see shadelab --help)"}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const test::CliResult r = two_ranks(c.good_args, c.bad_args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(error_lines(r.err), std::vector<std::string>{c.message}) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out));
    EXPECT_FALSE(std::filesystem::exists(dir / "f_0.png"));
    EXPECT_FALSE(std::filesystem::exists(dir / "sweep" / "sweep.csv"));
  }
}

// Ranks that read different image sizes stop before the reduction (it crashed rank 0), with a
// message naming both: tiles shared and objects shared.
TEST(Mpi, RanksThatReadDifferentSizesStopBeforeTheReduction) {
  if (!have_mpi()) GTEST_SKIP() << "built without MPI, or no mpirun";
  test::TempDir dir;
  const auto scene = bunny_and_teapot(dir);
  const std::string out = (dir / "o.png").string();
  for (const char* mode : {"tiles", "objects"}) {
    SCOPED_TRACE(mode);
    const test::CliResult r =
        two_ranks(fmt::format("render {} --distribute {} -q -o {}", scene.string(), mode, out),
                  fmt::format("render {} --distribute {} --width 100 -q -o {}", scene.string(),
                              mode, out));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(error_lines(r.err),
              std::vector<std::string>{
                  "shadelab: error: the ranks read different scenes: rank 1 has 100×120 at 4 spp "
                  "where rank 0 has 200×120 at 4 spp; every rank must read the same files"})
        << r.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

// A rank killed in the middle of its frame: mpirun ends the job (no rank waits for ever in the
// reduction), and no image is written.
TEST(Mpi, ARankKilledMidFrameEndsTheJob) {
  if (!have_mpi()) GTEST_SKIP() << "built without MPI, or no mpirun";
  test::TempDir dir;
  const auto scene = bunny_and_teapot(dir);
  const std::string out = (dir / "o.png").string();
  const std::string cmd = fmt::format(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 120 mpirun "
      "--oversubscribe -n 2 {} render {} --spp 256 --width 1280 --height 720 -q -o {} "
      ">/dev/null 2>&1 </dev/null & job=$!; "
      "for i in $(seq 100); do pid=$(pgrep -f '^{} render {} --spp 256' | sort -n | tail -1); "
      "[ -n \"$pid\" ] && break; sleep 0.1; done; sleep 1; "
      "kill -9 $pid; wait $job",
      test::shadelab_exe(), scene.string(), out, test::shadelab_exe(), scene.string());
  const int status = std::system(("bash " + dir.write("kill.sh", cmd).string()).c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  EXPECT_NE(code, 0);
  EXPECT_NE(code, 124) << "the job hung until the timeout";
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace shadelab
