// ParallelFor, ParallelRange and ThreadPool: every index once, whatever the thread count, loop
// after loop on one pool, and errors passed on.
#include "df3d/util/parallel.h"

#include "df3d/util/error.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace df3d {
namespace {

TEST(ParallelRange, CoversEveryIndexOnceInContiguousRanges) {
  for (const std::size_t n : {0u, 1u, 5u, 31u, 10000u}) {
    for (const int threads : {1, 2, 3}) {
      std::vector<std::atomic<int>> seen(n);
      std::atomic<int> ranges{0};
      ParallelRange(n, threads, [&](std::size_t begin, std::size_t end) {
        ASSERT_LT(begin, end);
        ASSERT_LE(end, n);
        for (std::size_t i = begin; i < end; ++i) ++seen[i];
        ++ranges;
      });
      for (std::size_t i = 0; i < n; ++i)
        ASSERT_EQ(seen[i].load(), 1) << n << " items, " << threads << " threads";
      EXPECT_LE(ranges.load(), static_cast<int>(n));
      if (n >= 100) {
        EXPECT_GE(ranges.load(), 16 * threads);  // several ranges per thread
      }
    }
  }
}

TEST(ParallelFor, RethrowsTheWorksError) {
  EXPECT_THROW(ParallelFor(100, 2,
                           [](std::size_t i) {
                             if (i == 7) throw std::runtime_error("item 7");
                           }),
               std::runtime_error);
}

TEST(ThreadPool, RunsManyLoopsInARowEachIndexOnce) {
  for (const int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    std::vector<long> sum(64, 0);
    // Loops of every size, back to back, as t-SNE's iterations run them; each loop must see the
    // previous one's writes.
    for (int loop = 0; loop < 2000; ++loop) {
      const std::size_t n = static_cast<std::size_t>(loop % 64);
      pool.Range(n, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) sum[i] += static_cast<long>(i) + 1;
      });
    }
    for (std::size_t i = 0; i < sum.size(); ++i) {
      long loops = 0;  // the loops of more than i items
      for (int loop = 0; loop < 2000; ++loop) loops += static_cast<std::size_t>(loop % 64) > i;
      ASSERT_EQ(sum[i], loops * static_cast<long>(i + 1)) << "index " << i << ", " << threads << " threads";
    }
  }
}

TEST(ThreadPool, RethrowsAnErrorAndKeepsWorking) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.For(1000,
                        [](std::size_t i) {
                          if (i == 500) throw std::runtime_error("item 500");
                        }),
               std::runtime_error);
  std::atomic<int> done{0};
  pool.For(1000, [&](std::size_t) { ++done; });
  EXPECT_EQ(done.load(), 1000);
}

TEST(ThreadPool, RefusesALoopStartedInsideOneOfItsLoops) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.For(8, [&](std::size_t) { pool.For(8, [](std::size_t) {}); }), InternalError);
  std::atomic<int> done{0};
  pool.For(8, [&](std::size_t) { ++done; });
  EXPECT_EQ(done.load(), 8);
}

}  // namespace
}  // namespace df3d
