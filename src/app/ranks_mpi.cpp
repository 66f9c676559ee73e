// The MPI module (rank_comm.h): MPI's calls for ranks.cpp, built into libshadelab-mpi.so with
// OpenMPI and loaded only under mpirun.
#include <mpi.h>

#include <algorithm>
#include <string>
#include <vector>

#include "app/rank_comm.h"

namespace shadelab::app {

namespace {

// MPI counts are ints: large arrays go in pieces of 1 GiB.
template <class T>
constexpr std::size_t kPiece = (std::size_t(1) << 30) / sizeof(T);

int g_rank = 0, g_size = 1;  // set by start()

// Reduces n values of every rank into rank 0's `data` (or, `everywhere`, every rank's), a piece
// at a time.
template <class T>
void reduce(T* data, std::size_t n, MPI_Datatype type, MPI_Op op, bool everywhere) {
  for (std::size_t at = 0; at < n; at += kPiece<T>) {
    const int count = int(n - at < kPiece<T> ? n - at : kPiece<T>);
    if (everywhere)
      MPI_Allreduce(MPI_IN_PLACE, data + at, count, type, op, MPI_COMM_WORLD);
    else if (g_rank == 0)
      MPI_Reduce(MPI_IN_PLACE, data + at, count, type, op, 0, MPI_COMM_WORLD);
    else
      MPI_Reduce(data + at, nullptr, count, type, op, 0, MPI_COMM_WORLD);
  }
}

RankComm::Composite g_composite = nullptr;

// A sample as MPI moves it: four floats (ranks.cpp checks DepthSample is so).
struct Four {
  float v[4];
};

// An operation MPI is told is not commutative: it then combines the ranks' data in rank order,
// `in` (the lower ranks') in front of `inout`.
void nearer(void* in, void* inout, int* len, MPI_Datatype*) {
  g_composite(static_cast<const DepthSample*>(in), static_cast<DepthSample*>(inout),
              std::size_t(*len));
}

struct Counter {
  MPI_Win window;
  long* cell = nullptr;
};

class MpiComm final : public RankComm {
 public:
  void start(int& argc, char**& argv, int& rank, int& size) const override {
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    g_rank = rank, g_size = size;
  }
  void stop() const override { MPI_Finalize(); }
  void abort(int code) const override { MPI_Abort(MPI_COMM_WORLD, code); }

  void sum_floats(float* data, std::size_t n, bool everywhere) const override {
    reduce(data, n, MPI_FLOAT, MPI_SUM, everywhere);
  }
  void max_ints(int* data, std::size_t n) const override {
    reduce(data, n, MPI_INT, MPI_MAX, true);
  }
  std::vector<double> gather_doubles(const std::vector<double>& values) const override {
    const int mine = int(values.size());
    std::vector<int> counts(g_rank == 0 ? std::size_t(g_size) : 0);
    MPI_Gather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<int> offsets(counts.size(), 0);
    int total = 0;
    for (std::size_t i = 0; i < counts.size(); ++i) offsets[i] = total, total += counts[i];
    std::vector<double> all(static_cast<std::size_t>(total));
    MPI_Gatherv(values.data(), mine, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
                MPI_DOUBLE, 0, MPI_COMM_WORLD);
    return all;
  }
  void nearest(DepthSample* samples, std::size_t n, Composite composite) const override {
    g_composite = composite;
    MPI_Datatype type;
    MPI_Type_contiguous(4, MPI_FLOAT, &type);
    MPI_Type_commit(&type);
    MPI_Op op;
    MPI_Op_create(&nearer, 0, &op);
    reduce(reinterpret_cast<Four*>(samples), n, type, op, false);
    MPI_Op_free(&op);
    MPI_Type_free(&type);
  }
  Bounds union_of(const Bounds& mine) const override {
    Bounds all = mine;
    MPI_Allreduce(&mine.lo.x, &all.lo.x, 3, MPI_FLOAT, MPI_MIN, MPI_COMM_WORLD);
    MPI_Allreduce(&mine.hi.x, &all.hi.x, 3, MPI_FLOAT, MPI_MAX, MPI_COMM_WORLD);
    return all;
  }

  int first_failure(bool failed, const std::string& error, int code, std::string& message,
                    int& message_code) const override {
    const int me = failed ? g_rank : g_size;
    int first = 0;
    MPI_Allreduce(&me, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (first == g_size) return first;
    int head[2] = {int(error.size()), code};
    MPI_Bcast(head, 2, MPI_INT, first, MPI_COMM_WORLD);
    message = first == g_rank ? error : std::string(std::size_t(head[0]), ' ');
    MPI_Bcast(message.data(), head[0], MPI_CHAR, first, MPI_COMM_WORLD);
    message_code = head[1];
    return first;
  }
  std::vector<long long> all_fours(const long long mine[4]) const override {
    std::vector<long long> all(4 * std::size_t(g_size));
    MPI_Allgather(mine, 4, MPI_LONG_LONG, all.data(), 4, MPI_LONG_LONG, MPI_COMM_WORLD);
    return all;
  }
  std::vector<std::string> host_names(const std::string& mine) const override {
    constexpr std::size_t kName = 256;
    char name[kName] = {};
    mine.copy(name, kName - 1);
    std::vector<char> all(g_rank == 0 ? kName * std::size_t(g_size) : 0);
    MPI_Gather(name, int(kName), MPI_CHAR, all.data(), int(kName), MPI_CHAR, 0, MPI_COMM_WORLD);
    std::vector<std::string> hosts;
    for (std::size_t r = 0; r < all.size() / kName; ++r) hosts.emplace_back(all.data() + kName * r);
    return hosts;
  }

  void* open_counter() const override {
    Counter* c = new Counter;
    MPI_Win_allocate(g_rank == 0 ? MPI_Aint(sizeof(long)) : 0, sizeof(long), MPI_INFO_NULL,
                     MPI_COMM_WORLD, &c->cell, &c->window);
    if (g_rank == 0) *c->cell = 0;
    MPI_Barrier(MPI_COMM_WORLD);  // the counter is 0 before anyone takes from it
    return c;
  }
  long take(void* counter) const override {
    Counter* c = static_cast<Counter*>(counter);
    const long one = 1;
    long got = 0;
    MPI_Win_lock(MPI_LOCK_SHARED, 0, 0, c->window);
    MPI_Fetch_and_op(&one, &got, MPI_LONG, 0, 0, MPI_SUM, c->window);
    MPI_Win_unlock(0, c->window);
    return got;
  }
  void close_counter(void* counter) const override {
    Counter* c = static_cast<Counter*>(counter);
    MPI_Barrier(MPI_COMM_WORLD);
    MPI_Win_free(&c->window);
    delete c;
  }
};

}  // namespace

}  // namespace shadelab::app

extern "C" __attribute__((visibility("default"))) const shadelab::app::RankComm*
shadelab_rank_comm_v1() {
  static const shadelab::app::MpiComm comm;
  return &comm;
}
