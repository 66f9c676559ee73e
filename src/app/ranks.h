// Several processes, one image or one sequence: the program's MPI layer. The same binary runs
// alone (no MPI is started unless the process was launched by mpirun) and under
// `mpirun -n R shadelab …`:
//   - a still: the tiles are shared round-robin (tile i to rank i % R), each rank leaves the
//     other ranks' pixels 0, and the float images are summed onto rank 0, which writes the file:
//     every pixel comes from exactly one rank, so the bytes are the single process's;
//   - a still with --distribute objects: each rank loads and renders its share of the objects,
//     keeping every sample's colour and nearness, and rank 0 keeps, sample by sample, the
//     nearest of the ranks' (a reduction), then averages the samples into pixels as one process
//     would: the bytes are the single process's except where two objects' hits are exactly as
//     near (a tie goes to the lower rank);
//   - a sequence: frames are taken from a counter on rank 0 (MPI_Fetch_and_op), so a rank that
//     finishes early takes the next frame; each rank writes the frames it rendered.
// MPI's calls are in a module of their own (rank_comm.h), loaded only under mpirun. Built
// without MPI (no libopenmpi-dev, or -DSHADELAB_MPI=OFF) every process is rank 0 of 1.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "frame/film.h"
#include "shadelab/prepare.h"

namespace shadelab::app {

struct Ranks {
  int rank = 0, size = 1;
  bool root() const { return rank == 0; }
};

// Starts MPI when mpirun started this process (OpenMPI's or PMIx's environment); else rank 0 of
// 1. Call once, before any thread is started.
void start_ranks(int& argc, char**& argv);
// Finalises MPI (if it was started).
void stop_ranks();
const Ranks& ranks();
// Ends every rank with `code` after one rank failed (the others would wait for it for ever).
[[noreturn]] void abort_ranks(int code);

// Sums n floats of every rank into rank 0's `data` (the others' are left as they were).
void sum_to_root(float* data, std::size_t n);
// Sums n floats (or takes the maximum of n ints) of every rank, into every rank's `data`.
void sum_everywhere(float* data, std::size_t n);
void max_everywhere(int* data, std::size_t n);
// Every rank's `values`, concatenated in rank order, on rank 0 (empty elsewhere).
std::vector<double> gather_to_root(const std::vector<double>& values);

// Every rank's samples composited on rank 0: each sample becomes the nearest of the ranks'
// (film.h), a tie going to the lower rank (the others' are left as they were).
void nearest_to_root(DepthSample* samples, std::size_t n);
// The box around every rank's box, on every rank.
Bounds union_of_bounds(const Bounds& mine);
// The checkpoint every rank reaches before the ranks' first collective: each brings its outcome
// so far ("" or its error and exit code) and what it read (the image's width, height and spp,
// and one more count `extra`, named `extra_what` in the message). Returns when every rank
// succeeded and read the same; otherwise throws, on every rank, the lowest failing rank's error
// (AgreedFailure), or names the first rank that read otherwise (exit 2). A rank that fails
// between checkpoints joins the next one with its error (main), so none waits for ever.
// With `last`, the ranks go on to collectives that cannot be joined: a rank failing after it
// ends them all (abort_ranks). Without MPI (or with one rank) it returns, or throws `error`.
struct Shape {
  long long width = 0, height = 0, spp = 0, extra = 0;
  const char* extra_what = "";
};
void agree(const Shape& shape, bool last, const std::string& error = "", int code = 0);
// Whether the ranks have passed the last checkpoint.
bool past_last_checkpoint();
// What agree() throws on every rank when a rank failed: the first failing rank's message and
// exit code, printed once (by rank 0).
struct AgreedFailure {
  std::string message;
  int code;
};

// Every rank's host name, in rank order, on rank 0 (this host's alone elsewhere).
std::vector<std::string> host_names();

// A counter shared by the ranks, on rank 0: next() returns 0, 1, 2, … across all of them.
class SharedCounter {
 public:
  SharedCounter();
  ~SharedCounter();
  SharedCounter(const SharedCounter&) = delete;
  SharedCounter& operator=(const SharedCounter&) = delete;
  long next();

 private:
  long local_ = 0;          // without MPI
  void* window_ = nullptr;  // the MPI module's counter
};

}  // namespace shadelab::app
