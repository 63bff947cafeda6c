// "No allocation in right-hand-side evaluations" (DEVELOPERS.md): count every operator new while the model and
// the closed loop are evaluated, in double and in AutoDiff.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "emff/sim/closed_loop.hpp"
#include "support/paper_design.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// Replacing the global allocation functions is the standard way to observe every heap allocation.
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace emff::sim {
namespace {

TEST(NoAllocation, ModelAndClosedLoopRightHandSides) {
  const test_support::PaperDesign paper;
  const model::TwoCraftModel& model = paper.model;
  const ClosedLoop loop(model, paper.gain);
  model::StateVector<double> x = loop.trim().state(100.0);
  x(model::kR) *= 1.1;
  const model::InputVector<double> u = loop.trim().input();

  const long before = g_allocations.load();
  model::StateVector<double> sink = model.state_derivative(x, u);
  sink += loop.state_derivative(100.0, x);
  const auto J = loop.jacobian(100.0, x);
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "heap allocations during right-hand side and Jacobian evaluation";
  EXPECT_TRUE(sink.allFinite());
  EXPECT_TRUE(J.allFinite());
}

}  // namespace
}  // namespace emff::sim
