// Running independent pieces of work on several threads.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace df3d {

// Number of threads to use for `requested` (0 = every core this process may use).
int ResolveThreads(int requested);

// A fixed set of threads for many short parallel loops in a row (t-SNE runs five per
// iteration): starting threads for each loop costs about 50 µs here, waking pooled ones a few.
// Idle workers spin for a moment (the next loop usually follows within microseconds) and then
// sleep. One loop at a time: `work` must not start a loop on the same pool.
class ThreadPool {
 public:
  explicit ThreadPool(int threads);  // 0 = every core; the calling thread is one of them
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls work(i) for every i in [0, count), each thread taking the next index as it finishes
  // one. The first exception thrown by `work` stops the handing out of indices and is rethrown
  // here once every thread has stopped.
  void For(std::size_t count, const std::function<void(std::size_t)>& work);
  // Calls work(begin, end) over [0, n) cut into contiguous ranges, 16 per thread (a task per
  // item would cost more than a cheap item; several per thread even out uneven ones), as For.
  void Range(std::size_t n, const std::function<void(std::size_t, std::size_t)>& work);

 private:
  void Worker();
  void Stop();       // ends and joins the workers
  void TakeItems();  // runs items of the current loop until none are left or one failed

  std::vector<std::thread> workers_;
  std::mutex mutex_;  // guards the sleep of idle workers, and error_
  std::condition_variable wake_;
  std::atomic<std::uint64_t> loop_{0};  // number of the current loop; workers wait for a new one
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  std::atomic<int> busy_{0};  // workers not yet done with the current loop
  const std::function<void(std::size_t)>* work_ = nullptr;
  std::size_t count_ = 0;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> failed_{false};
  std::exception_ptr error_;
};

// As ThreadPool::For on up to `threads` threads (0 = every core), started for this call.
void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& work);

// As ThreadPool::Range on up to `threads` threads (0 = every core), started for this call.
void ParallelRange(std::size_t n, int threads, const std::function<void(std::size_t, std::size_t)>& work);

}  // namespace df3d
