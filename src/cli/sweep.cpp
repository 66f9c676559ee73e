// `shadelab sweep`: its output folder checked, the scene read, app::plan_sweep and
// app::run_sweep, and the report written (sweep.csv, sweep.json, reference.png, the plots) and
// printed.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include "app/ranks.h"
#include "app/sweep.h"
#include "base/input.h"
#include "commands.h"
#include "image/output.h"
#include "kPlotSweepPy.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/names.h"
#include "shadelab/scene.h"

extern char** environ;

namespace shadelab::cli {

namespace {

using app::SweepReport;

std::string describe(const SweepRun& r) {
  return fmt::format("{} {} t={} {} spp{}{} ({:.1f} ms, RMSE {:.3g})", name_of(r.c.core),
                     name_of(r.c.shading), r.c.tessellation, r.c.spp,
                     r.c.interp == Interp::Screen ? " screen" : "",
                     r.c.shadow_map ? fmt::format(" map {}²", r.c.shadow_map) : "", 1e3 * r.seconds,
                     r.all.rmse);
}

// Runs a program with these arguments — no shell, so a path is never parsed as a command — its
// stdout to /dev/null and its stderr into `err`, and waits for it. Returns its exit status, or
// -1 when it could not be started (no such program) or did not exit by itself.
int run_program(const std::vector<std::string>& args, std::string& err) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) return -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDERR_FILENO);
  std::fflush(stdout);
  pid_t pid = 0;
  const int spawned = ::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_fds[1]);
  if (spawned == 0) {
    char buf[4096];
    for (ssize_t n; (n = ::read(pipe_fds[0], buf, sizeof buf)) != 0;) {
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) break;
      err.append(buf, std::size_t(n));
      if (err.size() > 65536) err.erase(0, err.size() - 65536);  // the end says why
    }
  }
  ::close(pipe_fds[0]);
  if (spawned != 0) return -1;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The last line of a program's stderr that says anything.
std::string last_line(const std::string& text) {
  const std::size_t end = text.find_last_not_of(" \t\r\n");
  if (end == std::string::npos) return "it exited with an error and said nothing";
  const std::size_t start = text.rfind('\n', end) + 1;  // npos + 1 == 0: the first line
  return text.substr(start, end + 1 - start);
}

// The plot script's exit status for "matplotlib is missing" (bench/plot_sweep.py).
constexpr int kNoMatplotlib = 5;

// sweep.csv, sweep.json, reference.png and the plots, committed together: the plots are drawn
// first, by the compiled-in script with Debian's matplotlib, into a staging folder beside them,
// so that a plot that cannot be written (a full disk) fails the sweep (RunError, exit 3) with
// nothing of it replaced. Without python3 or matplotlib the rest is written and the plots are
// not. Returns whether they were made.
bool write_sweep(const SweepReport& r, const Image& ref, const std::filesystem::path& dir) {
  const std::string csv = app::sweep_csv(r);
  const std::string json = app::sweep_json(r);

  const std::filesystem::path staging = dir / fmt::format(".sweep-plots.tmp.{}", ::getpid());
  std::error_code ec;
  std::filesystem::remove_all(staging, ec);
  if (!std::filesystem::create_directory(staging, ec) || ec)
    throw RunError(fmt::format("{}: cannot be made: {}", staging.string(), ec.message()));
  struct RemoveStaging {
    const std::filesystem::path& path;
    ~RemoveStaging() {
      std::error_code e;
      std::filesystem::remove_all(path, e);
    }
  } remove_staging{staging};
  write_file_atomically((staging / "sweep.json").string(), json);
  write_file_atomically((staging / "plot_sweep.py").string(), kPlotSweepPy);
  std::string said;
  const int status =
      run_program({"/usr/bin/python3", (staging / "plot_sweep.py").string(), staging.string()}, said);
  if (status != 0 && status != kNoMatplotlib && status != -1)
    throw RunError(fmt::format("sweep: the plots could not be made ({})", last_line(said)));

  std::vector<std::unique_ptr<OutputFile>> files;
  const auto file = [&](const char* name) {
    files.push_back(std::make_unique<OutputFile>((dir / name).string()));
    return files.back().get();
  };
  file("sweep.csv")->write(csv);
  file("sweep.json")->write(json);
  write_image(ref, *file("reference.png"));
  if (status == 0)
    for (const char* plot : {"error_vs_time.png", "convergence.png", "shadows.png"})
      if (std::filesystem::exists(staging / plot, ec))
        file(plot)->write(read_regular_file(staging / plot, (staging / plot).string(),
                                            std::uint64_t(1) << 30, "a plot"));
  std::vector<OutputFile*> all;
  for (auto& f : files) all.push_back(f.get());
  commit_together(all);
  return status == 0;
}

void print_sweep(const SweepReport& r, const std::string& output, bool plotted) {
  const bool has_maps = std::any_of(r.runs.begin(), r.runs.end(),
                                    [](const SweepRun& run) { return run.c.shadow_map > 0; });
  fmt::print(
      "sweep {}: {} runs at {}×{}, reference {} spp in {:.1f} s ({} → {} spp: RMSE {:.2g}, max "
      "{:.2g})\n",
      r.scene, r.runs.size(), r.width, r.height, r.reference_spp, r.reference_seconds,
      r.quarter_spp, r.reference_spp, r.convergence.rmse, r.convergence.max_error);
  for (const auto& [m, o] : r.orders) fmt::print("  order   {:8} {:.2f}\n", m, o);
  for (const auto& [budget, run] : r.winners)
    fmt::print("  ≤ {:3.0f} ms  {}\n", 1e3 * budget,
               run ? describe(*run) : std::string("nothing that fast"));
  fmt::print("  Pareto  {} runs; wrote {}/sweep.csv, sweep.json, reference.png{}\n",
             r.pareto.size(), output,
             plotted ? std::string(", error_vs_time.png, convergence.png") +
                           (has_maps ? ", shadows.png" : "")
                     : " (no plots: /usr/bin/python3 with matplotlib is missing)");
}

}  // namespace

int run_sweep(const SweepArgs& args) {
  app::check(args.options);
  // The output directory first: a path that cannot take the results is exit 2 before any work.
  // As render's -o: the folder it goes in must exist (the directory itself is made).
  std::error_code ec;
  std::filesystem::path dir(args.output);
  if (!dir.has_filename()) dir = dir.parent_path();  // "sweep/"
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw InputError(fmt::format("-o {}: is not a directory", args.output));
  const std::filesystem::path parent = dir.has_parent_path() ? dir.parent_path() : ".";
  if (!std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(parent, ec))
    throw InputError(
        fmt::format("-o {}: directory '{}' does not exist", args.output, parent.string()));
  std::filesystem::create_directory(dir, ec);
  if (ec)
    throw InputError(
        fmt::format("-o {}: cannot create the directory: {}", args.output, ec.message()));
  check_output_file((dir / "sweep.csv").string(), "-o");

  if (is_model_file(args.scene))
    throw InputError(fmt::format("{}: a sweep measures tessellations against true surfaces, and "
                                 "a model file has none (sweep a scene of shapes)",
                                 args.scene));
  if (args.options.threads && *args.options.threads > 0)
    set_default_threads(*args.options.threads);  // the reader too
  const SceneFile file = load_scene(args.scene);
  if (!args.quiet) print_warnings(file.scene);
  app::SweepOptions options = args.options;
  options.progress = !args.quiet;
  const app::SweepPlan plan = app::plan_sweep(file, options);
  const std::size_t runs = plan.combos.size();
  if (!args.quiet && app::ranks().root())
    fmt::print("sweep {}: {} run{} of {} frame{} each, after the reference\n", plan.file.scene.name,
               runs, runs == 1 ? "" : "s", options.repeat, options.repeat == 1 ? "" : "s");
  const app::SweepResult result = app::run_sweep(plan, options);
  if (!app::ranks().root()) return kExitOk;  // rank 0 writes the one report
  const SweepReport& report = result.report;
  if (report.noise.noisy() && !args.quiet)
    fmt::print(stderr,
               "shadelab: warning: a run's frame times spread by {:.0f} % of its median, more "
               "than the {:.0f} % between the closest runs of the Pareto front: the ranking and "
               "the equal-time winners may be noise (a quieter machine or a larger --repeat)\n",
               100 * report.noise.spread, 100 * report.noise.gap);
  const bool plotted = write_sweep(report, result.reference, dir);
  if (!args.quiet) print_sweep(report, args.output, plotted);
  return kExitOk;
}

}  // namespace shadelab::cli
