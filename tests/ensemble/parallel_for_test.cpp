#include "emff/ensemble/parallel_for.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <numeric>
#include <stdexcept>
#include <thread>
#include <vector>

namespace emff::ensemble {
namespace {

TEST(ParallelFor, RunsEveryIndexExactlyOnceForAnyThreadCount) {
  std::vector<long> indices(500);
  std::iota(indices.begin(), indices.end(), 0L);
  for (int threads : {1, 2, 7, 0}) {
    std::vector<std::atomic<int>> hits(indices.size());
    parallel_for(indices, threads, [&](long i) { hits[static_cast<std::size_t>(i)]++; });
    for (const auto& h : hits) ASSERT_EQ(h.load(), 1) << threads << " threads";
  }
}

TEST(ParallelFor, TheFirstExceptionStopsTheHandOutAndIsRethrown) {
  std::vector<long> indices(1000);
  std::iota(indices.begin(), indices.end(), 0L);
  std::atomic<int> ran{0};
  EXPECT_THROW(parallel_for(indices, 2,
                            [&](long i) {
                              ++ran;
                              if (i == 10) throw std::runtime_error("task 10");
                              // Tasks that take a while: with instant ones the other thread could take all 1000
                              // before the throwing one records its exception (a real race, seen once in ctest).
                              if (i > 10) std::this_thread::sleep_for(std::chrono::milliseconds(1));
                            }),
               std::runtime_error);
  EXPECT_LT(ran.load(), 100);
}

TEST(ParallelFor, NoTasksIsNoWork) {
  EXPECT_NO_THROW(parallel_for({}, 4, [](long) { throw std::logic_error("never"); }));
}

}  // namespace
}  // namespace emff::ensemble
