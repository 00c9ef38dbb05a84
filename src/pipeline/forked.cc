#include "df3d/pipeline/forked.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <map>
#include <vector>

#include "df3d/util/error.h"
#include "df3d/util/interrupt.h"

namespace df3d::pipeline {
namespace {

struct Child {
  int task = 0;
  int fd = -1;          // read end of its pipe
  std::string pending;  // text after the last newline
};

void DeliverLines(Child& child, const ForkedCallbacks& callbacks, bool final) {
  std::size_t start = 0;
  for (std::size_t nl; (nl = child.pending.find('\n', start)) != std::string::npos; start = nl + 1) {
    if (callbacks.on_line) callbacks.on_line(child.task, child.pending.substr(start, nl - start));
  }
  child.pending.erase(0, start);
  if (final && !child.pending.empty()) {
    if (callbacks.on_line) callbacks.on_line(child.task, child.pending);
    child.pending.clear();
  }
}

int ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace

bool RunForked(int count, int jobs, const ForkedCallbacks& callbacks) {
  const InterruptScope signals;
  std::map<pid_t, Child> running;
  int next = 0;
  bool interrupted = false;
  while (next < count || !running.empty()) {
    if (InterruptScope::Received().load() != 0 && !interrupted) {
      interrupted = true;
      for (const auto& [pid, child] : running) ::kill(pid, InterruptScope::Received().load());
    }
    while (!interrupted && next < count && static_cast<int>(running.size()) < std::max(1, jobs)) {
      int fds[2];
      if (::pipe2(fds, O_CLOEXEC) != 0) throw InternalError(std::string("pipe: ") + std::strerror(errno));
      const pid_t pid = ::fork();
      if (pid < 0) throw InternalError(std::string("fork: ") + std::strerror(errno));
      if (pid == 0) {
        ::close(fds[0]);
        ::signal(SIGINT, SIG_DFL);
        ::signal(SIGTERM, SIG_DFL);
        const int fd = fds[1];
        const SendLine send = [fd](const std::string& line) {
          const std::string text = line + "\n";
          for (std::size_t done = 0; done < text.size();) {
            const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
            if (n <= 0 && errno != EINTR) return;
            if (n > 0) done += static_cast<std::size_t>(n);
          }
        };
        int code = 1;
        try {
          code = callbacks.run(next, send);
        } catch (...) {
          code = 1;
        }
        ::_exit(code);
      }
      ::close(fds[1]);
      running[pid] = {next, fds[0], ""};
      ++next;
    }
    // Wait for output (or a second) from any child, then reap those that ended.
    std::vector<pollfd> polls;
    for (const auto& [pid, child] : running) polls.push_back({child.fd, POLLIN, 0});
    if (!polls.empty()) ::poll(polls.data(), polls.size(), 1000);
    for (auto& [pid, child] : running) {
      char buffer[4096];
      for (;;) {
        pollfd one{child.fd, POLLIN, 0};
        if (::poll(&one, 1, 0) <= 0 || !(one.revents & (POLLIN | POLLHUP))) break;
        const ssize_t n = ::read(child.fd, buffer, sizeof(buffer));
        if (n <= 0) break;
        child.pending.append(buffer, static_cast<std::size_t>(n));
      }
      DeliverLines(child, callbacks, false);
    }
    for (auto it = running.begin(); it != running.end();) {
      int status = 0;
      const pid_t done = ::waitpid(it->first, &status, WNOHANG);
      if (done != it->first) {
        ++it;
        continue;
      }
      // Whatever the child wrote before it ended.
      char buffer[4096];
      for (ssize_t n; (n = ::read(it->second.fd, buffer, sizeof(buffer))) > 0;)
        it->second.pending.append(buffer, static_cast<std::size_t>(n));
      DeliverLines(it->second, callbacks, true);
      ::close(it->second.fd);
      if (callbacks.on_exit) callbacks.on_exit(it->second.task, ExitCode(status));
      it = running.erase(it);
    }
  }
  return interrupted;
}

}  // namespace df3d::pipeline
