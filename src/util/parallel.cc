#include "df3d/util/parallel.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "df3d/util/error.h"

namespace df3d {
namespace {

// How long an idle worker spins before it sleeps.
constexpr auto kSpin = std::chrono::microseconds(100);

void Pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#else
  std::this_thread::yield();
#endif
}

}  // namespace

int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

ThreadPool::ThreadPool(int threads) {
  const int n = ResolveThreads(threads);
  workers_.reserve(static_cast<std::size_t>(n - 1));
  try {
    for (int t = 1; t < n; ++t) workers_.emplace_back([this] { Worker(); });
  } catch (...) {  // a thread could not start: the ones that did are stopped before the error goes on
    Stop();
    throw;
  }
}

ThreadPool::~ThreadPool() { Stop(); }

void ThreadPool::Stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    loop_.fetch_add(1);
  }
  wake_.notify_all();
  for (std::thread& worker : workers_) worker.join();
}

void ThreadPool::Worker() {
  std::uint64_t seen = 0;
  for (;;) {
    const auto sleep_at = std::chrono::steady_clock::now() + kSpin;
    for (int spins = 1; loop_.load(std::memory_order_acquire) == seen; ++spins) {
      if (spins % 64 != 0 || std::chrono::steady_clock::now() < sleep_at) {
        Pause();
        continue;
      }
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return loop_.load(std::memory_order_acquire) != seen; });
    }
    seen = loop_.load(std::memory_order_acquire);
    if (stop_) return;
    TakeItems();
    busy_.fetch_sub(1, std::memory_order_release);
  }
}

void ThreadPool::TakeItems() {
  while (!failed_.load(std::memory_order_relaxed)) {
    const std::size_t i = next_.fetch_add(1, std::memory_order_relaxed);
    if (i >= count_) return;
    try {
      (*work_)(i);
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = std::current_exception();
      failed_ = true;
    }
  }
}

void ThreadPool::For(std::size_t count, const std::function<void(std::size_t)>& work) {
  if (workers_.empty() || count <= 1) {
    for (std::size_t i = 0; i < count; ++i) work(i);
    return;
  }
  DF3D_CHECK(!running_.exchange(true));  // not from inside a loop of this pool
  work_ = &work;
  count_ = count;
  next_ = 0;
  failed_ = false;
  error_ = nullptr;
  busy_.store(static_cast<int>(workers_.size()));
  {
    std::lock_guard lock(mutex_);  // a worker about to sleep sees the new loop or gets the wake
    loop_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  TakeItems();
  for (int spins = 1; busy_.load(std::memory_order_acquire) != 0; ++spins) {
    if (spins % 64 == 0) {
      std::this_thread::yield();
    } else {
      Pause();
    }
  }
  running_ = false;
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

void ThreadPool::Range(std::size_t n, const std::function<void(std::size_t, std::size_t)>& work) {
  const std::size_t chunks = std::min<std::size_t>(n, static_cast<std::size_t>(size()) * 16);
  if (chunks == 0) return;
  For(chunks, [&](std::size_t c) { work(c * n / chunks, (c + 1) * n / chunks); });
}

void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& work) {
  if (count == 0) return;
  ThreadPool(static_cast<int>(std::min<std::size_t>(ResolveThreads(threads), count))).For(count, work);
}

void ParallelRange(std::size_t n, int threads, const std::function<void(std::size_t, std::size_t)>& work) {
  if (n == 0) return;
  ThreadPool(static_cast<int>(std::min<std::size_t>(ResolveThreads(threads), n))).Range(n, work);
}

}  // namespace df3d
