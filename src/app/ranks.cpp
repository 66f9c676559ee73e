#include "ranks.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

#include <fmt/format.h>

#include "app/rank_comm.h"
#include "base/companion.h"
#include "frame/film.h"
#include "shadelab/error.h"

namespace shadelab::app {

namespace {

Ranks g_ranks;
// The MPI module once MPI is started (only a program built with it starts it): null alone.
const RankComm* g_comm = nullptr;

// The ranks' exchanges: with several ranks, the module's; alone, none.
const RankComm* several() {
  return g_comm && g_ranks.size > 1 ? g_comm : nullptr;
}

#ifdef SHADELAB_MPI_BUILD_PATH
// The MPI module, loaded once (rank_comm.h); a RunError when it cannot be.
const RankComm* load_comm() {
  const std::string path = find_companion("libshadelab-mpi.so", "MPI module", "SHADELAB_MPI",
                                          SHADELAB_MPI_BUILD_PATH, false);
  void* module = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);  // kept for the process's life
  if (!module) throw RunError(fmt::format("{}: cannot be loaded: {}", path, ::dlerror()));
  using Entry = const RankComm* (*)();
  const auto entry = reinterpret_cast<Entry>(::dlsym(module, "shadelab_rank_comm_v1"));
  if (!entry) throw RunError(fmt::format("{}: is not shadelab's MPI module", path));
  return entry();
}
#endif

}  // namespace

void start_ranks(int& argc, char**& argv) {
#ifdef SHADELAB_MPI_BUILD_PATH
  // mpirun (OpenMPI) or a PMIx launcher sets these; a process started by hand has neither.
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMIX_RANK")) return;
  const RankComm* comm = load_comm();
  comm->start(argc, argv, g_ranks.rank, g_ranks.size);
  g_comm = comm;
#else
  (void)argc, (void)argv;
#endif
}

void stop_ranks() {
  if (g_comm) g_comm->stop();
  g_comm = nullptr;
}

const Ranks& ranks() { return g_ranks; }

void abort_ranks(int code) {
  if (const RankComm* comm = several()) comm->abort(code);
  std::exit(code);
}

void sum_to_root(float* data, std::size_t n) {
  if (const RankComm* comm = several()) comm->sum_floats(data, n, false);
}

void sum_everywhere(float* data, std::size_t n) {
  if (const RankComm* comm = several()) comm->sum_floats(data, n, true);
}

void max_everywhere(int* data, std::size_t n) {
  if (const RankComm* comm = several()) comm->max_ints(data, n);
}

std::vector<double> gather_to_root(const std::vector<double>& values) {
  if (const RankComm* comm = several()) return comm->gather_doubles(values);
  return values;
}

static_assert(sizeof(DepthSample) == 4 * sizeof(float),
              "the MPI module moves samples as four floats");

void nearest_to_root(DepthSample* samples, std::size_t n) {
  if (const RankComm* comm = several()) comm->nearest(samples, n, &composite_nearer);
}

Bounds union_of_bounds(const Bounds& mine) {
  if (const RankComm* comm = several()) return comm->union_of(mine);
  return mine;
}

namespace {
bool g_past_last = false;
}  // namespace

bool past_last_checkpoint() { return g_past_last; }

void agree(const Shape& shape, bool last, const std::string& error, int code) {
  const RankComm* comm = several();
  if (!comm) {
    if (!error.empty()) throw AgreedFailure{error, code};
    return;
  }
  // The lowest failing rank's message and code, on every rank.
  std::string message;
  int message_code = 0;
  const int first = comm->first_failure(!error.empty(), error, code, message, message_code);
  if (first < g_ranks.size)  // a failure of rank 0's is the single process's; another's names it
    throw AgreedFailure{first == 0 ? message : fmt::format("rank {}: {}", first, message),
                        message_code};
  // Every rank's shape, on every rank: the first that differs from rank 0's is named.
  const long long mine[4] = {shape.width, shape.height, shape.spp, shape.extra};
  const std::vector<long long> all = comm->all_fours(mine);
  const auto describe = [&](std::size_t r) {
    const long long* v = all.data() + 4 * r;
    return fmt::format("{}×{} at {} spp{}", v[0], v[1], v[2],
                       *shape.extra_what ? fmt::format(", {} {}", v[3], shape.extra_what) : "");
  };
  for (std::size_t r = 1; r < std::size_t(g_ranks.size); ++r)
    if (!std::equal(all.begin() + 4 * std::ptrdiff_t(r), all.begin() + 4 * std::ptrdiff_t(r) + 4,
                    all.begin()))
      throw AgreedFailure{
          fmt::format("the ranks read different scenes: rank {} has {} where rank 0 has {}; "
                      "every rank must read the same files",
                      r, describe(r), describe(0)),
          2};
  g_past_last = last;
}

std::vector<std::string> host_names() {
  char name[256] = {};
  ::gethostname(name, sizeof name - 1);
  if (const RankComm* comm = several()) {
    std::vector<std::string> hosts = comm->host_names(name);
    if (g_ranks.root()) return hosts;
  }
  return {name};
}

SharedCounter::SharedCounter() {
  if (const RankComm* comm = several()) window_ = comm->open_counter();
}

SharedCounter::~SharedCounter() {
  if (window_) g_comm->close_counter(window_);
}

long SharedCounter::next() {
  if (window_) return g_comm->take(window_);
  return local_++;
}

}  // namespace shadelab::app
