// A progress bar on stderr, ticked once per tile from any thread (after pbrt's
// ProgressReporter): redrawn at most kRedrawsPerSecond times, with elapsed and remaining time;
// and/or a watch told the stage and the fraction done as often, and once at 1 (a program that
// embeds the library: the Python module's progress= callback). Disabled, a tick costs one
// predictable branch.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

#include "shadelab/options.h"  // ProgressWatch

namespace shadelab {

class Progress {
 public:
  static constexpr int kRedrawsPerSecond = 10;

  // The bar only if `enabled` and stderr is a terminal; the watch if it is set.
  Progress(std::string title, std::size_t total, bool enabled, ProgressWatch watch = {});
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
  ProgressWatch watch_;
  bool finished_ = false;
  std::atomic<std::size_t> count_{0};
  std::mutex draw_mutex_;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace shadelab
