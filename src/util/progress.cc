#include "df3d/util/progress.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace df3d {
namespace {

std::string FormatDuration(double seconds) {
  const long total = std::lround(std::max(0.0, seconds));
  const long h = total / 3600, m = (total / 60) % 60, s = total % 60;
  return h > 0 ? fmt::format("{}:{:02}:{:02}", h, m, s) : fmt::format("{}:{:02}", m, s);
}

}  // namespace

std::string FormatProgress(const std::string& label, std::size_t done, std::size_t total, double elapsed_s,
                           int bar_width) {
  std::string text = label;
  if (bar_width > 0 && total > 0) {
    const auto filled = static_cast<int>(
        std::min<std::size_t>(bar_width, done * static_cast<std::size_t>(bar_width) / total));
    text += " [" + std::string(filled, '#') + std::string(bar_width - filled, '.') + "]";
  }
  text += fmt::format(" {}/{}", done, total);
  if (elapsed_s > 0.0 && done > 0) {
    const double rate = static_cast<double>(done) / elapsed_s;
    text += rate >= 10.0 ? fmt::format("  {:.0f}/s", rate) : fmt::format("  {:.2f}/s", rate);
    if (done < total) {
      text += "  ETA " + FormatDuration(static_cast<double>(total - done) / rate);
    } else {
      text += "  in " + FormatDuration(elapsed_s);
    }
  }
  return text;
}

ProgressBar::ProgressBar(std::string label, std::size_t total, const ProgressOptions& options,
                         std::FILE* terminal)
    : label_(std::move(label)),
      total_(total),
      options_(options),
      terminal_(terminal),
      mode_(options.mode),
      start_(Clock::now()),
      last_report_(start_) {
  if (mode_ == ProgressOptions::Mode::kAuto) {
    const bool tty = terminal_ != nullptr && ::isatty(::fileno(terminal_));
    mode_ = tty ? ProgressOptions::Mode::kBar : ProgressOptions::Mode::kLines;
  }
}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Advance(std::size_t steps) {
  std::lock_guard lock(mutex_);
  done_ = std::min(total_, done_ + steps);
  const double since = std::chrono::duration<double>(Clock::now() - last_report_).count();
  const double interval =
      mode_ == ProgressOptions::Mode::kBar ? options_.bar_interval_s : options_.line_interval_s;
  if (since >= interval) Report(false);
}

void ProgressBar::Finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  Report(true);
}

void ProgressBar::Report(bool final) {
  last_report_ = Clock::now();
  const double elapsed = std::chrono::duration<double>(last_report_ - start_).count();
  switch (mode_) {
    case ProgressOptions::Mode::kBar:
      std::fprintf(terminal_, "\r%s\033[K%s",
                   FormatProgress(label_, done_, total_, elapsed, options_.bar_width).c_str(),
                   final ? "\n" : "");
      std::fflush(terminal_);
      break;
    case ProgressOptions::Mode::kLines:
      spdlog::info("{}", FormatProgress(label_, done_, total_, elapsed, 0));
      break;
    default:
      break;
  }
}

}  // namespace df3d
