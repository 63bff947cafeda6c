#pragma once
/// Cooperative cancellation of long computations (SIGINT and SIGTERM in the CLI): a process-wide flag that a signal
/// handler may set (async-signal-safe), checked by the integrator after every internal step, which then throws
/// Cancelled. Everything on the way out is released by its owner (RAII), so partial outputs are removed.
#include <stdexcept>
#include <string>

namespace emff::sim {

/// Thrown where a computation noticed the request: the run is abandoned, not failed.
class Cancelled : public std::runtime_error {
 public:
  explicit Cancelled(const std::string& where) : std::runtime_error("interrupted " + where) {}
};

/// Sets the flag; safe to call from a signal handler.
void request_cancellation() noexcept;
/// Whether the flag is set.
[[nodiscard]] bool cancellation_requested() noexcept;
/// Clears it (tests, and a CLI that handled the interruption).
void reset_cancellation() noexcept;
/// Throws Cancelled(where) when the flag is set.
void throw_if_cancelled(const std::string& where);

}  // namespace emff::sim
