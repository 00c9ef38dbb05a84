// Progress of a long loop: a bar with rate and ETA on a terminal, plain periodic log lines
// otherwise (a log file, CI, a batch job).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <mutex>
#include <string>

namespace df3d {

struct ProgressOptions {
  enum class Mode { kAuto, kBar, kLines, kOff };
  // kAuto: a bar when stderr is a terminal, log lines otherwise.
  Mode mode = Mode::kAuto;
  // Seconds between two plain log lines (kLines).
  double line_interval_s = 10.0;
  // Seconds between two redraws of the bar (kBar).
  double bar_interval_s = 0.1;
  // Width of the bar in characters.
  int bar_width = 30;
};

// "label [#########.........] 30/100  12.5/s  ETA 0:05" (the bar only when bar_width > 0).
std::string FormatProgress(const std::string& label, std::size_t done, std::size_t total, double elapsed_s,
                           int bar_width);

// Thread-safe: Advance() may be called from worker threads.
class ProgressBar {
 public:
  ProgressBar(std::string label, std::size_t total, const ProgressOptions& options = {},
              std::FILE* terminal = stderr);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void Advance(std::size_t steps = 1);
  // Draws the final state once; called by the destructor if not before.
  void Finish();

 private:
  using Clock = std::chrono::steady_clock;
  void Report(bool final);

  std::string label_;
  std::size_t total_;
  ProgressOptions options_;
  std::FILE* terminal_;
  ProgressOptions::Mode mode_;
  std::mutex mutex_;
  std::size_t done_ = 0;
  bool finished_ = false;
  Clock::time_point start_;
  Clock::time_point last_report_;
};

}  // namespace df3d
