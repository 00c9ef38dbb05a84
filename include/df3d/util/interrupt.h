// Ctrl-C (SIGINT) and SIGTERM as a request to stop, for commands that end their work cleanly.
#pragma once

#include <atomic>
#include <csignal>

namespace df3d {

// While it lives, SIGINT and SIGTERM do not end the process: they set Received(), which the
// work polls; the previous handlers come back on destruction. One at a time per process.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

  // The signal received since the scope began (SIGINT or SIGTERM), 0 if none.
  static const std::atomic<int>& Received();

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

}  // namespace df3d
