#include "df3d/util/interrupt.h"

namespace df3d {
namespace {

// A signal handler can only set a flag; this is that flag, process-wide by nature.
std::atomic<int>& Flag() {
  static std::atomic<int> received{0};  // NOLINT: signal handling is process-wide
  return received;
}

void Record(int signal) { Flag().store(signal); }

}  // namespace

InterruptScope::InterruptScope() {
  Flag().store(0);
  struct sigaction action {};
  action.sa_handler = Record;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, &old_int_);
  sigaction(SIGTERM, &action, &old_term_);
}

InterruptScope::~InterruptScope() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

const std::atomic<int>& InterruptScope::Received() { return Flag(); }

}  // namespace df3d
