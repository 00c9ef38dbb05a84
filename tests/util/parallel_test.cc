// ParallelFor and ParallelRange: every index once, whatever the thread count, and errors passed on.
#include "df3d/util/parallel.h"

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

}  // namespace
}  // namespace df3d
