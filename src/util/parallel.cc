#include "df3d/util/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace df3d {

int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& work) {
  const auto workers = static_cast<std::size_t>(std::min<std::size_t>(ResolveThreads(threads), count));
  if (workers <= 1) {
    for (std::size_t i = 0; i < count; ++i) work(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto run = [&] {
    while (!failed.load()) {
      const std::size_t i = next.fetch_add(1);
      if (i >= count) return;
      try {
        work(i);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < workers; ++t) pool.emplace_back(run);
  run();
  for (auto& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
}

void ParallelRange(std::size_t n, int threads, const std::function<void(std::size_t, std::size_t)>& work) {
  const std::size_t chunks = std::min<std::size_t>(n, static_cast<std::size_t>(ResolveThreads(threads)) * 16);
  if (chunks == 0) return;
  ParallelFor(chunks, threads, [&](std::size_t c) { work(c * n / chunks, (c + 1) * n / chunks); });
}

}  // namespace df3d
