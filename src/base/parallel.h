// The one parallel runtime every layer uses: parallel loops over an index range, the tile
// schedule of every frame, the thread count, denormals flushed to zero in every thread that
// renders, and the cancel check of a program that embeds the library. OpenMP underneath; no
// other file starts a parallel region but the cores' own.
#pragma once

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <stdexcept>
#include <vector>

namespace shadelab {

// Denormals flushed to zero in this thread (Embree's advice; the shading core's pow relies on it).
void enable_flush_to_zero();
// The same in a parallel region, and on the thread that started the region (its master) for the
// guard's life only: its mode before is given back after, so that a program calling the library
// (the Python module, another C++ program) keeps its own arithmetic. OpenMP's own threads keep
// the mode, as they always did.
class FlushToZero {
 public:
  FlushToZero();
  ~FlushToZero();
  FlushToZero(const FlushToZero&) = delete;
  FlushToZero& operator=(const FlushToZero&) = delete;

 private:
  unsigned saved_;
  bool master_;
};
// Orders this thread's non-temporal stores (resolve_tile's, film.h) before what follows: a
// frame's last act in each thread, so that the image is whole when the frame returns.
void fence_streaming_stores();

// 0 → all hardware threads.
int resolve_threads(int requested);

// The threads a parallel loop of this thread uses when it is given none (0): all hardware
// threads until set. The CLI sets it once from --threads for the whole run, so that the readers
// and the image writer obey it as the frame does.
void set_default_threads(int threads);
int default_threads();

// For its lifetime, OpenMP's parallel regions started from this thread without a num_threads
// clause use `threads` threads (0: all): how a stage such as prepare() obeys --threads.
class ScopedThreads {
 public:
  explicit ScopedThreads(int threads);
  ~ScopedThreads();
  ScopedThreads(const ScopedThreads&) = delete;
  ScopedThreads& operator=(const ScopedThreads&) = delete;

 private:
  int previous_;
};

// The team a loop runs on: `threads` threads, or the default (0: default_threads()).
inline int team_size(int threads) {
  return threads > 0 ? threads : default_threads();
}

// body(i) for every i in [0, n), split into one contiguous run a thread (a static schedule).
template <class Body>
void parallel_for(int threads, std::ptrdiff_t n, Body&& body) {
#pragma omp parallel for schedule(static) num_threads(team_size(threads))
  for (std::ptrdiff_t i = 0; i < n; ++i) body(i);
}

// The same with denormals flushed to zero in every thread (FlushToZero): a loop that evaluates
// the illumination model, as the cores' threads do.
template <class Body>
void parallel_for_flushed(int threads, std::ptrdiff_t n, Body&& body) {
#pragma omp parallel num_threads(team_size(threads))
  {
    const FlushToZero ftz;
#pragma omp for schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) body(i);
  }
}

// body(i, thread) for every i in [0, n), handed out one at a time (a dynamic schedule), thread
// in [0, team_size(threads)): for items of uneven cost, each thread keeping its own scratch.
template <class Body>
void parallel_for_dynamic(int threads, std::ptrdiff_t n, Body&& body) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(team_size(threads))
  for (std::ptrdiff_t i = 0; i < n; ++i) body(i, omp_get_thread_num());
}

// How many i in [0, n) count(i) is true of, counted in parallel (a static schedule).
template <class Count>
std::size_t parallel_count(int threads, std::ptrdiff_t n, Count&& count) {
  std::size_t total = 0;
#pragma omp parallel for schedule(static) num_threads(team_size(threads)) reduction(+ : total)
  for (std::ptrdiff_t i = 0; i < n; ++i) total += count(i) ? 1 : 0;
  return total;
}

// body(me, team) once on each thread of a team of team_size(threads): for work a thread
// partitions itself (by its number, `me` of `team`).
template <class Body>
void parallel_team(int threads, Body&& body) {
#pragma omp parallel num_threads(team_size(threads))
  body(omp_get_thread_num(), omp_get_num_threads());
}

// body(k) for every piece k of `pieces`, a thread a piece; then the first exception a piece
// threw, in the pieces' order, is rethrown.
template <class Body>
void parallel_pieces(std::size_t pieces, Body&& body) {
  std::vector<std::exception_ptr> failed(pieces);
#pragma omp parallel for schedule(static, 1) num_threads(int(pieces)) if (pieces > 1)
  for (std::size_t k = 0; k < pieces; ++k) {
    try {
      body(k);
    } catch (...) {
      failed[k] = std::current_exception();
    }
  }
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
}

// A frame stopped from outside: by a program that embeds the library (the Python module, on
// Ctrl-C) and sets a check. The check is asked by the thread that started the frame, between its
// tiles; once it says stop, no tile is begun, and the schedule throws Cancelled when every
// thread is out of it (nothing leaves an OpenMP region half-done).
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("the frame was cancelled") {}
};
using CancelCheck = bool (*)();
void set_cancel_check(CancelCheck check);  // nullptr (the default): frames are never stopped
CancelCheck cancel_check();

// The frame's schedule: items (a frame's tiles) handed out dynamically to `threads` threads, FTZ/DAZ
// on in each. Calls body(item, thread) for every item in [0, items), thread in
// [0, resolve_threads(threads)); throws Cancelled when the cancel check stopped it.
template <class Body>
void parallel_schedule(int items, int threads, Body&& body) {
  const int nthreads = resolve_threads(threads);
  // Items are handed out in chunks, ~kChunksPerThread per thread: one atomic per 8×8 tile,
  // contended by two hardware threads, cost ~10 % of a 1080p frame; chunks keep the balance.
  constexpr int kChunksPerThread = 64;
  const int chunk = std::max(1, items / (nthreads * kChunksPerThread));
  const CancelCheck check = cancel_check();
  std::atomic<bool> stop{false};
#pragma omp parallel num_threads(nthreads)
  {
    const FlushToZero ftz;
    const int me = omp_get_thread_num();
#pragma omp for schedule(dynamic, chunk) nowait
    for (int t = 0; t < items; ++t) {
      if (check) {
        if (me == 0 && check()) stop.store(true, std::memory_order_relaxed);
        if (stop.load(std::memory_order_relaxed)) continue;
      }
      body(t, me);
    }
    fence_streaming_stores();  // once a thread, before the region's closing barrier
  }
  if (stop.load()) throw Cancelled();
}

}  // namespace shadelab
