// A progress bar on stderr, ticked once per tile from any thread (after pbrt's
// ProgressReporter): redrawn at most kRedrawsPerSecond times, with elapsed and remaining time.
// Disabled, a tick costs one predictable branch.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace shadelab {

class Progress {
 public:
  static constexpr int kRedrawsPerSecond = 10;

  // Enabled only if `enabled` and stderr is a terminal.
  Progress(std::string title, std::size_t total, bool enabled);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void tick(std::size_t n = 1);
  // Draws the full bar and ends the line (once).
  void done();

 private:
  void draw(std::size_t done_count, bool final);

  std::string title_;
  std::size_t total_;
  bool enabled_;
  bool finished_ = false;
  std::atomic<std::size_t> count_{0};
  std::mutex draw_mutex_;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace shadelab
