#include "base/parallel.h"

#include <immintrin.h>
#include <omp.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

namespace shadelab {

void fence_streaming_stores() {
  _mm_sfence();
}

void enable_flush_to_zero() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

FlushToZero::FlushToZero() : saved_(_mm_getcsr()), master_(omp_get_thread_num() == 0) {
  enable_flush_to_zero();
}
FlushToZero::~FlushToZero() {
  if (master_) _mm_setcsr(saved_);
}

namespace {
std::atomic<CancelCheck> g_cancel_check{nullptr};
}  // namespace

void set_cancel_check(CancelCheck check) {
  g_cancel_check.store(check);
}
CancelCheck cancel_check() {
  return g_cancel_check.load();
}

int resolve_threads(int requested) {
  return requested > 0 ? requested : omp_get_num_procs();
}

ScopedThreads::ScopedThreads(int threads) : previous_(omp_get_max_threads()) {
  omp_set_num_threads(resolve_threads(threads));
}
ScopedThreads::~ScopedThreads() {
  omp_set_num_threads(previous_);
}

void set_default_threads(int threads) {
  omp_set_num_threads(resolve_threads(threads));
}
int default_threads() {
  return omp_get_max_threads();
}

}  // namespace shadelab
