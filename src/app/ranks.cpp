#include "ranks.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

#include <fmt/format.h>

#ifdef SHADELAB_HAVE_MPI
#include <mpi.h>
#endif

namespace shadelab::app {

namespace {

Ranks g_ranks;
[[maybe_unused]] bool g_started = false;  // MPI_Init ran (only an MPI build starts it)

}  // namespace

void start_ranks(int& argc, char**& argv) {
#ifdef SHADELAB_HAVE_MPI
  // mpirun (OpenMPI) or a PMIx launcher sets these; a process started by hand has neither.
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMIX_RANK")) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  g_started = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_ranks.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_ranks.size);
#else
  (void)argc, (void)argv;
#endif
}

void stop_ranks() {
#ifdef SHADELAB_HAVE_MPI
  if (g_started) MPI_Finalize();
  g_started = false;
#endif
}

const Ranks& ranks() { return g_ranks; }

void abort_ranks(int code) {
#ifdef SHADELAB_HAVE_MPI
  if (g_started && g_ranks.size > 1) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

#ifdef SHADELAB_HAVE_MPI
namespace {

// MPI counts are ints: large arrays go in pieces of 1 GiB.
template <class T>
constexpr std::size_t kPiece = (std::size_t(1) << 30) / sizeof(T);

// Reduces n values of every rank into rank 0's `data` (or, `everywhere`, every rank's), a piece
// at a time.
template <class T>
void reduce(T* data, std::size_t n, MPI_Datatype type, MPI_Op op, bool everywhere) {
  if (!g_started || g_ranks.size == 1) return;
  for (std::size_t at = 0; at < n; at += kPiece<T>) {
    const int count = int(n - at < kPiece<T> ? n - at : kPiece<T>);
    if (everywhere)
      MPI_Allreduce(MPI_IN_PLACE, data + at, count, type, op, MPI_COMM_WORLD);
    else if (g_ranks.root())
      MPI_Reduce(MPI_IN_PLACE, data + at, count, type, op, 0, MPI_COMM_WORLD);
    else
      MPI_Reduce(data + at, nullptr, count, type, op, 0, MPI_COMM_WORLD);
  }
}

}  // namespace
#endif

void sum_to_root(float* data, std::size_t n) {
#ifdef SHADELAB_HAVE_MPI
  reduce(data, n, MPI_FLOAT, MPI_SUM, false);
#else
  (void)data, (void)n;
#endif
}

void sum_everywhere(float* data, std::size_t n) {
#ifdef SHADELAB_HAVE_MPI
  reduce(data, n, MPI_FLOAT, MPI_SUM, true);
#else
  (void)data, (void)n;
#endif
}

void max_everywhere(int* data, std::size_t n) {
#ifdef SHADELAB_HAVE_MPI
  reduce(data, n, MPI_INT, MPI_MAX, true);
#else
  (void)data, (void)n;
#endif
}

std::vector<double> gather_to_root(const std::vector<double>& values) {
#ifdef SHADELAB_HAVE_MPI
  if (g_started && g_ranks.size > 1) {
    const int mine = int(values.size());
    std::vector<int> counts(g_ranks.root() ? std::size_t(g_ranks.size) : 0);
    MPI_Gather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<int> offsets(counts.size(), 0);
    int total = 0;
    for (std::size_t i = 0; i < counts.size(); ++i) offsets[i] = total, total += counts[i];
    std::vector<double> all(static_cast<std::size_t>(total));
    MPI_Gatherv(values.data(), mine, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
                MPI_DOUBLE, 0, MPI_COMM_WORLD);
    return all;
  }
#endif
  return values;
}

#ifdef SHADELAB_HAVE_MPI
namespace {

// An operation MPI is told is not commutative: it then combines the ranks' data in rank order,
// `in` (the lower ranks') in front of `inout`.
void nearer(void* in, void* inout, int* len, MPI_Datatype*) {
  composite_nearer(static_cast<const DepthSample*>(in), static_cast<DepthSample*>(inout),
                   std::size_t(*len));
}

}  // namespace
#endif

void nearest_to_root(DepthSample* samples, std::size_t n) {
#ifdef SHADELAB_HAVE_MPI
  if (!g_started || g_ranks.size == 1) return;
  MPI_Datatype type;
  MPI_Type_contiguous(4, MPI_FLOAT, &type);
  MPI_Type_commit(&type);
  MPI_Op op;
  MPI_Op_create(&nearer, 0, &op);
  reduce(samples, n, type, op, false);
  MPI_Op_free(&op);
  MPI_Type_free(&type);
#else
  (void)samples, (void)n;
#endif
}

Bounds union_of_bounds(const Bounds& mine) {
  Bounds all = mine;
#ifdef SHADELAB_HAVE_MPI
  if (g_started && g_ranks.size > 1) {
    MPI_Allreduce(&mine.lo.x, &all.lo.x, 3, MPI_FLOAT, MPI_MIN, MPI_COMM_WORLD);
    MPI_Allreduce(&mine.hi.x, &all.hi.x, 3, MPI_FLOAT, MPI_MAX, MPI_COMM_WORLD);
  }
#endif
  return all;
}

namespace {
bool g_past_last = false;
}  // namespace

bool past_last_checkpoint() { return g_past_last; }

void agree(const Shape& shape, bool last, const std::string& error, int code) {
#ifdef SHADELAB_HAVE_MPI
  if (g_started && g_ranks.size > 1) {
    // The lowest failing rank's message and code, on every rank.
    const int me = error.empty() ? g_ranks.size : g_ranks.rank;
    int first = 0;
    MPI_Allreduce(&me, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (first < g_ranks.size) {
      int head[2] = {int(error.size()), code};
      MPI_Bcast(head, 2, MPI_INT, first, MPI_COMM_WORLD);
      std::string message = first == g_ranks.rank ? error : std::string(std::size_t(head[0]), ' ');
      MPI_Bcast(message.data(), head[0], MPI_CHAR, first, MPI_COMM_WORLD);
      // A failure of rank 0's is the single process's; another's names its rank.
      throw AgreedFailure{first == 0 ? message : fmt::format("rank {}: {}", first, message),
                          head[1]};
    }
    // Every rank's shape, on every rank: the first that differs from rank 0's is named.
    const long long mine[4] = {shape.width, shape.height, shape.spp, shape.extra};
    std::vector<long long> all(4 * std::size_t(g_ranks.size));
    MPI_Allgather(mine, 4, MPI_LONG_LONG, all.data(), 4, MPI_LONG_LONG, MPI_COMM_WORLD);
    const auto describe = [&](std::size_t r) {
      const long long* v = all.data() + 4 * r;
      return fmt::format("{}×{} at {} spp{}", v[0], v[1], v[2],
                         *shape.extra_what ? fmt::format(", {} {}", v[3], shape.extra_what) : "");
    };
    for (std::size_t r = 1; r < std::size_t(g_ranks.size); ++r)
      if (!std::equal(all.begin() + 4 * r, all.begin() + 4 * r + 4, all.begin()))
        throw AgreedFailure{
            fmt::format("the ranks read different scenes: rank {} has {} where rank 0 has {}; "
                        "every rank must read the same files",
                        r, describe(r), describe(0)),
            2};
    g_past_last = last;
    return;
  }
#endif
  (void)shape, (void)last;
  if (!error.empty()) throw AgreedFailure{error, code};
}

std::vector<std::string> host_names() {
  char name[256] = {};
  ::gethostname(name, sizeof name - 1);
  std::vector<std::string> hosts{name};
#ifdef SHADELAB_HAVE_MPI
  if (g_started && g_ranks.size > 1) {
    std::vector<char> all(g_ranks.root() ? sizeof name * std::size_t(g_ranks.size) : 0);
    MPI_Gather(name, sizeof name, MPI_CHAR, all.data(), sizeof name, MPI_CHAR, 0, MPI_COMM_WORLD);
    if (g_ranks.root()) {
      hosts.clear();
      for (int r = 0; r < g_ranks.size; ++r) hosts.emplace_back(all.data() + sizeof name * r);
    }
  }
#endif
  return hosts;
}

SharedCounter::SharedCounter() {
#ifdef SHADELAB_HAVE_MPI
  if (!g_started || g_ranks.size == 1) return;
  MPI_Win win;
  MPI_Win_allocate(g_ranks.root() ? MPI_Aint(sizeof(long)) : 0, sizeof(long), MPI_INFO_NULL,
                   MPI_COMM_WORLD, &cell_, &win);
  if (g_ranks.root()) *cell_ = 0;
  MPI_Barrier(MPI_COMM_WORLD);  // the counter is 0 before anyone takes from it
  window_ = new MPI_Win(win);
#endif
}

SharedCounter::~SharedCounter() {
#ifdef SHADELAB_HAVE_MPI
  if (!window_) return;
  MPI_Win* win = static_cast<MPI_Win*>(window_);
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Win_free(win);
  delete win;
#endif
}

long SharedCounter::next() {
#ifdef SHADELAB_HAVE_MPI
  if (window_) {
    MPI_Win win = *static_cast<MPI_Win*>(window_);
    const long one = 1;
    long got = 0;
    MPI_Win_lock(MPI_LOCK_SHARED, 0, 0, win);
    MPI_Fetch_and_op(&one, &got, MPI_LONG, 0, 0, MPI_SUM, win);
    MPI_Win_unlock(0, win);
    return got;
  }
#endif
  return local_++;
}

}  // namespace shadelab::app
