#include "emff/sim/cancellation.hpp"

#include <atomic>

namespace emff::sim {

namespace {
// Lock-free (static_assert below), so storing to it from a signal handler is safe.
std::atomic<bool> g_cancellation_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free);
}  // namespace

void request_cancellation() noexcept { g_cancellation_requested.store(true, std::memory_order_relaxed); }
bool cancellation_requested() noexcept { return g_cancellation_requested.load(std::memory_order_relaxed); }
void reset_cancellation() noexcept { g_cancellation_requested.store(false, std::memory_order_relaxed); }

void throw_if_cancelled(const std::string& where) {
  if (cancellation_requested()) throw Cancelled(where);
}

}  // namespace emff::sim
