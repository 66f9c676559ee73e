#include "base/progress.h"

#include <unistd.h>

#include <cstdio>

#include <fmt/format.h>

namespace shadelab {

Progress::Progress(std::string title, std::size_t total, bool enabled, ProgressWatch watch)
    : title_(std::move(title)),
      total_(total ? total : 1),
      enabled_(enabled && ::isatty(STDERR_FILENO)),
      watch_(std::move(watch)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  if (enabled_ && !finished_) std::fputs("\n", stderr);
}

void Progress::tick(std::size_t n) {
  // Disabled, a tick touches nothing shared: an atomic add per tile, bounced between cores, cost
  // 19 % of a 1080p flat frame of 8×8 tiles (perf).
  if (!enabled_ && !watch_) return;
  const std::size_t now_done = count_.fetch_add(n, std::memory_order_relaxed) + n;
  std::unique_lock<std::mutex> lock(draw_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // another thread is drawing; this tick shows next time
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(1000 / kRedrawsPerSecond)) return;
  last_draw_ = now;
  if (enabled_) draw(now_done, false);
  if (watch_) watch_(title_, std::min(1.0, double(now_done) / double(total_)));
}

void Progress::done() {
  // A bar over several frames (--repeat) is done when all of its ticks are.
  if ((!enabled_ && !watch_) || finished_ || count_.load(std::memory_order_relaxed) < total_)
    return;
  std::lock_guard<std::mutex> lock(draw_mutex_);
  if (enabled_) draw(total_, true), std::fputs("\n", stderr);
  if (watch_) watch_(title_, 1.0);
  finished_ = true;
}

void Progress::draw(std::size_t done_count, bool final) {
  constexpr int kBarWidth = 30;
  const double fraction = std::min(1.0, double(done_count) / double(total_));
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int filled = int(fraction * kBarWidth);
  std::string bar(std::size_t(filled), '=');
  if (filled < kBarWidth) bar += '>', bar.append(std::size_t(kBarWidth - filled - 1), ' ');
  // Below 1 % done the rate is too uncertain to extrapolate.
  const std::string remaining =
      final || fraction < 0.01 ? "" : fmt::format(", {:.1f}s left", elapsed / fraction - elapsed);
  // \033[K erases what a longer earlier line left ("…, 12.3s left") after this one.
  fmt::print(stderr, "\r{} [{}] {:3.0f}% {:.1f}s{}\033[K", title_, bar, 100.0 * fraction,
             elapsed, remaining);
  std::fflush(stderr);
}

}  // namespace shadelab
