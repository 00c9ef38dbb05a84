// Running independent pieces of work on several threads.
#pragma once

#include <cstddef>
#include <functional>

namespace df3d {

// Number of threads to use for `requested` (0 = every core this process may use).
int ResolveThreads(int requested);

// Calls work(i) for every i in [0, count) on up to `threads` threads (0 = every core), each
// thread taking the next index as it finishes one. The first exception thrown by `work` stops
// the handing out of indices and is rethrown here once every thread has stopped.
void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& work);

// Calls work(begin, end) over [0, n) cut into contiguous ranges, 16 per thread (a task per item
// would cost more than a cheap item; several per thread even out uneven ones), as ParallelFor.
void ParallelRange(std::size_t n, int threads, const std::function<void(std::size_t, std::size_t)>& work);

}  // namespace df3d
