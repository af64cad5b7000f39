// parallelFor: every item once, any thread count, exceptions come back to the caller.
#include "faep/common/parallel.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

TEST(ParallelFor, EveryItemExactlyOnce) {
  for (int threads : {1, 2, 3, 8}) {
    std::vector<int> hits(1000, 0);
    faep::parallelFor(hits.size(), threads, [&](size_t i) { hits[i] += 1; });
    for (int h : hits) ASSERT_EQ(h, 1) << threads << " threads";
  }
  int calls = 0;
  faep::parallelFor(0, 4, [&](size_t) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(ParallelFor, RethrowsTheException) {
  EXPECT_THROW(faep::parallelFor(100, 3, [](size_t i) {
                 if (i == 37) throw std::runtime_error("item 37");
               }),
               std::runtime_error);
}
