// The MPI module's interface. OpenMPI is linked into a module of its own (libshadelab-mpi.so,
// ranks_mpi.cpp), which ranks.cpp loads with dlopen only in a process that mpirun started:
// linked into the program, OpenMPI's libraries cost every process ~2 ms to load, which a render
// alone, `info`, `--help` and a bad input's error would otherwise pay. The module holds MPI's
// calls and no policy: what the ranks make of the exchanges (the messages, the single
// process's fallbacks) is ranks.cpp's.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "shadelab/prepare.h"

namespace shadelab {
struct DepthSample;  // frame/film.h: the module passes them on, as MPI_FLOAT fours
}

namespace shadelab::app {

struct RankComm {
  virtual ~RankComm() = default;

  // MPI_Init (MPI_THREAD_FUNNELED); this process's rank and the ranks' count.
  virtual void start(int& argc, char**& argv, int& rank, int& size) const = 0;
  virtual void stop() const = 0;           // MPI_Finalize
  virtual void abort(int code) const = 0;  // MPI_Abort: every rank ends with `code`

  // Sums n floats onto rank 0 (or, `everywhere`, onto every rank); the maximum of n ints on
  // every rank.
  virtual void sum_floats(float* data, std::size_t n, bool everywhere) const = 0;
  virtual void max_ints(int* data, std::size_t n) const = 0;
  // Every rank's values, concatenated in rank order, on rank 0 (empty elsewhere).
  virtual std::vector<double> gather_doubles(const std::vector<double>& values) const = 0;
  // Composites every rank's samples onto rank 0 with `composite`, applied in rank order.
  using Composite = void (*)(const DepthSample* front, DepthSample* back, std::size_t n);
  virtual void nearest(DepthSample* samples, std::size_t n, Composite composite) const = 0;
  // The box round every rank's box, on every rank.
  virtual Bounds union_of(const Bounds& mine) const = 0;

  // The lowest rank that brings an error (`failed`), or the ranks' count when none does; that
  // rank's message and code, on every rank.
  virtual int first_failure(bool failed, const std::string& error, int code, std::string& message,
                            int& message_code) const = 0;
  // Every rank's four numbers, in rank order, on every rank.
  virtual std::vector<long long> all_fours(const long long mine[4]) const = 0;
  // Every rank's host name, in rank order, on rank 0 (empty elsewhere).
  virtual std::vector<std::string> host_names(const std::string& mine) const = 0;

  // A counter on rank 0 that every rank takes from (one-sided MPI_Fetch_and_op): opened and
  // closed by every rank together.
  virtual void* open_counter() const = 0;
  virtual long take(void* counter) const = 0;
  virtual void close_counter(void* counter) const = 0;
};

}  // namespace shadelab::app

// The module's one entry point.
extern "C" const shadelab::app::RankComm* shadelab_rank_comm_v1();
