// "No allocation in right-hand-side evaluations" (DEVELOPERS.md), in double and in AutoDiff.
//
// Eigen allocates with malloc (Eigen::internal::aligned_malloc), not operator new, so counting operator new alone
// cannot fail. Two independent checks:
//  - every build: malloc, calloc, realloc and the aligned allocators are interposed (glibc forwards to its
//    __libc_* entry points) and counted, with operator new on top; a control case proves the counter sees an Eigen
//    allocation. Under AddressSanitizer, which owns malloc and operator new, both replacements are left out.
//  - builds with EIGEN_RUNTIME_NO_MALLOC (the sanitize preset): Eigen's own guard is switched off around the
//    evaluation, so any heap allocation by Eigen asserts; a death test proves the guard fires.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "emff/model/n_craft_model.hpp"
#include "emff/sim/pair_closed_loop.hpp"
#include "support/paper_design.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

#if defined(__SANITIZE_ADDRESS__)  // GCC
#define EMFF_UNDER_ASAN 1
#elif defined(__has_feature)  // clang
#if __has_feature(address_sanitizer)
#define EMFF_UNDER_ASAN 1
#endif
#endif
#if defined(EMFF_UNDER_ASAN)
#define EMFF_COUNTS_MALLOC 0
#else
#define EMFF_COUNTS_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) {
  ++g_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  ++g_allocations;
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) {
  ++g_allocations;
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  ++g_allocations;
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  ++g_allocations;
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  ++g_allocations;
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : ENOMEM;
}
void free(void* p) { __libc_free(p); }
}
#endif

// operator new is counted too (libstdc++'s forwards to malloc, which would count it already; a replacement that
// did not would still be seen here). Not under AddressSanitizer: it owns operator new as well, and a replacement
// of some of its forms (valijson allocates through others) would pair ASan's new with our delete.
#if EMFF_COUNTS_MALLOC
// new and delete are a matched malloc/free pair; GCC 12 inlines the replacement delete into gtest's `new`
// expressions and then warns of a mismatch it cannot see through.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace emff::sim {
namespace {

/// Evaluates the model's and the closed loop's right-hand sides and the exact Jacobian once; returns the number of
/// allocations counted while doing so (with Eigen's runtime guard armed where it exists).
long allocations_in_rhs_and_jacobian(const test_support::PaperDesign& paper, bool* finite) {
  const model::TwoCraftModel& model = paper.model;
  const PairClosedLoop loop(model, paper.gain);
  model::StateVector<double> x = loop.trim().state(100.0);
  x(model::kR) *= 1.1;
  const model::InputVector<double> u = loop.trim().input();
  model::StateVector<double> sink;
  const long before = g_allocations.load();
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(false);
#endif
  sink = model.state_derivative(x, u);
  sink += loop.state_derivative(100.0, x);
  const auto J = loop.jacobian(100.0, x);
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(true);
#endif
  const long after = g_allocations.load();
  *finite = sink.allFinite() && J.allFinite();
  return after - before;
}

TEST(NoAllocation, ModelAndClosedLoopRightHandSides) {
  const test_support::PaperDesign paper;
  bool finite = false;
  EXPECT_EQ(allocations_in_rhs_and_jacobian(paper, &finite), 0)
      << "heap allocations (malloc family or operator new) during right-hand side and Jacobian evaluation";
  EXPECT_TRUE(finite);
}

/// Three craft on a line with dipoles and motor torques, one with torque-source wheels.
std::vector<model::FreeCraftParameters> three_craft_on_a_line() {
  std::vector<model::FreeCraftParameters> craft(3);
  craft[1].wheel_axial_inertia_kg_m2 = {0.0, 0.0, 0.1};  // one with torque sources
  return craft;
}

/// Evaluates the N-craft model's workspace forms of ẋ and ∂ẋ/∂x once and checks that nothing was allocated.
void expect_no_allocation_in_n_craft_evaluations(const model::NCraftModel& model) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(model.state_size()), u = Eigen::VectorXd::Zero(model.input_size());
  for (int i = 0; i < 3; ++i) {
    x.segment<3>(model::CraftStateLayout::start(i)) = Eigen::Vector3d(15.0 * (i - 1), 0.3 * i, 0.0);
    x.segment<4>(model::CraftStateLayout::start(i) + model::CraftStateLayout::kQuaternion) =
        Eigen::Vector4d(1, 0.01 * i, 0, 0).normalized();
    x.segment<3>(model::CraftStateLayout::start(i) + model::CraftStateLayout::kWheelRate) =
        Eigen::Vector3d(1.0, -2.0, -300.0);
    u.segment<3>(model::CraftInputLayout::start(i)) = Eigen::Vector3d(2e4, 1e3 * i, 0.0);
    u.segment<3>(model::CraftInputLayout::start(i) + model::CraftInputLayout::kMotorTorque) =
        Eigen::Vector3d(1e-3, 0, 1e-2);
  }
  model::NCraftWorkspace<double> workspace(model);
  model::NCraftJacobianWorkspace jacobian_workspace(model);
  Eigen::VectorXd xdot(model.state_size());
  Eigen::MatrixXd J(model.state_size(), model.state_size());
  const long before = g_allocations.load();
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(false);
#endif
  model.state_derivative<double>(x, u, xdot, workspace);
  model.state_jacobian(x, u, J, jacobian_workspace);
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(true);
#endif
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "heap allocations in the N-craft right-hand side or Jacobian";
  EXPECT_TRUE(xdot.allFinite() && J.allFinite());
  EXPECT_GT(J.cwiseAbs().maxCoeff(), 0.0);
}

TEST(NoAllocation, NCraftRightHandSideAndJacobian) {
  expect_no_allocation_in_n_craft_evaluations(model::NCraftModel(three_craft_on_a_line()));
}

TEST(NoAllocation, NCraftNearFieldRightHandSideAndJacobian) {
  // The coils' quadrature rule is built once, by with_near_field; the loads' quadrature then allocates nothing.
  model::CoilGeometry coils;
  coils.quadrature_nodes = 8;
  expect_no_allocation_in_n_craft_evaluations(model::NCraftModel(three_craft_on_a_line()).with_near_field(coils));
}

// The control: the counter does see what Eigen allocates (a run-time-sized vector), so the test above can fail.
TEST(NoAllocation, TheCounterSeesEigenHeapAllocations) {
  if (!EMFF_COUNTS_MALLOC) GTEST_SKIP() << "AddressSanitizer owns malloc; EIGEN_RUNTIME_NO_MALLOC checks instead";
  const long before = g_allocations.load();
  Eigen::VectorXd v = Eigen::VectorXd::Constant(64, 1.0);
  const long after = g_allocations.load();
  EXPECT_GE(after - before, 1) << "an Eigen::VectorXd of 64 doubles was not counted";
  EXPECT_EQ(v.sum(), 64.0);
}

#ifdef EIGEN_RUNTIME_NO_MALLOC
// The guard's control: with malloc forbidden, an Eigen heap allocation aborts.
TEST(NoAllocationDeathTest, EigensGuardFiresOnAHeapAllocation) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(64);
        v.setOnes();
        std::printf("%g\n", v.sum());
      },
      "heap allocation is forbidden");
}
#endif

}  // namespace
}  // namespace emff::sim
