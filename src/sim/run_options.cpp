#include "emff/sim/run_options.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "emff/sim/output_grid.hpp"

namespace emff::sim {

IntegratorOptions closed_loop_integrator_defaults() {
  IntegratorOptions o;
  o.method = Method::kBdf;
  o.nonlinear_solver = NonlinearSolver::kNewton;
  o.jacobian = JacobianSource::kExact;
  o.relative_tolerance = 1e-10;
  o.max_steps = 100'000;
  return o;
}

Eigen::VectorXd seeded_unit_draws(std::uint64_t seed, Eigen::Index count) {
  std::mt19937_64 engine(seed);
  Eigen::VectorXd u(count);
  for (Eigen::Index i = 0; i < count; ++i) {
    // The top 53 bits as a double in [0, 1): portable, unlike std::uniform_real_distribution's algorithm.
    const double unit = static_cast<double>(engine() >> 11) * 0x1.0p-53;
    u(i) = 2.0 * unit - 1.0;
  }
  return u;
}

void validate(const Perturbation& perturbation) {
  if (!(perturbation.size >= 0.0 && perturbation.size <= kMaxPerturbationSize)) {
    throw std::invalid_argument(fmt::format(
        "the perturbation size {} is outside [0, {:g}] (a fraction of each start coordinate's natural scale; 0 "
        "switches it off)",
        perturbation.size, kMaxPerturbationSize));
  }
}

void validate(const RunOptions& o) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(o.horizon_s) || !positive(o.output_interval_s)) {
    throw std::invalid_argument(
        fmt::format("closed-loop run: horizon_s ({}) and output_interval_s ({}) must be finite and > 0", o.horizon_s,
                    o.output_interval_s));
  }
  if (!(std::isfinite(o.initial_output_interval_s) && o.initial_output_interval_s >= 0.0) ||
      !(std::isfinite(o.initial_output_until_s) && o.initial_output_until_s >= 0.0)) {
    throw std::invalid_argument("closed-loop run: the initial output grid must be finite and >= 0 (0: off)");
  }
  if (!o.start.allFinite()) throw std::invalid_argument("closed-loop run: the start is not finite");
  if (!positive(o.bounds.separation_fraction) || !(o.bounds.separation_fraction < 1.0) ||
      !positive(o.bounds.escape_fraction) || !positive(o.bounds.angle_rad) || !positive(o.bounds.rate_per_s)) {
    throw std::invalid_argument(
        "closed-loop run: the divergence bounds must be finite and > 0, the collision fraction below 1");
  }
  if (!positive(o.limits.separation_fraction) || !positive(o.limits.angle_rad) || !positive(o.limits.rate_per_s)) {
    throw std::invalid_argument("closed-loop run: the deviation limits must be finite and > 0");
  }
  if (!(o.convergence_fraction > 0.0 && o.convergence_fraction <= 1.0)) {
    throw std::invalid_argument("closed-loop run: convergence_fraction must lie in (0, 1]");
  }
  if (!(o.settling_fraction > 0.0 && o.settling_fraction <= 1.0)) {
    throw std::invalid_argument("closed-loop run: settling_fraction must lie in (0, 1]");
  }
  validate(o.perturbation);
}

std::vector<double> closed_loop_output_times(const RunOptions& options) {
  validate(options);
  if (!options.output_times_s.empty()) {
    const std::vector<double>& t = options.output_times_s;
    require_output_count(static_cast<double>(t.size()), "the explicit output times");
    if (t.size() < 2 || t.front() != 0.0 || t.back() != options.horizon_s) {
      throw std::invalid_argument(fmt::format(
          "closed-loop run: explicit output times must run from 0 to the horizon {:g} s, at least two of them (given "
          "{} from {:g} to {:g} s)",
          options.horizon_s, t.size(), t.front(), t.back()));
    }
    for (std::size_t i = 1; i < t.size(); ++i) {
      if (!(std::isfinite(t[i]) && t[i] > t[i - 1])) {
        throw std::invalid_argument(fmt::format(
            "closed-loop run: explicit output times must be finite and strictly increasing; entry {} ({:g}) follows "
            "{:g}",
            i, t[i], t[i - 1]));
      }
    }
    return t;
  }
  const double fine_until = options.initial_output_interval_s > 0
                                ? std::min(std::max(options.initial_output_until_s, 0.0), options.horizon_s)
                                : 0.0;
  // Count in floating point first: a tiny interval or a huge horizon must be refused, not overflow a long.
  const double fine = fine_until > 0 ? std::ceil(fine_until / options.initial_output_interval_s - 1e-9) : 0.0;
  const double coarse = std::ceil((options.horizon_s - fine_until) / options.output_interval_s - 1e-9);
  require_output_count(fine + coarse + 1,
                       fmt::format("horizon_s {:g} s, output_interval_s {:g} s, initial_output_interval_s {:g} s until "
                                   "{:g} s",
                                   options.horizon_s, options.output_interval_s, options.initial_output_interval_s,
                                   options.initial_output_until_s));
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(fine + coarse + 1));
  for (long k = 0; k < static_cast<long>(fine); ++k) {
    times.push_back(static_cast<double>(k) * options.initial_output_interval_s);
  }
  for (long k = 0; k <= static_cast<long>(coarse); ++k) {
    times.push_back(std::min(fine_until + static_cast<double>(k) * options.output_interval_s, options.horizon_s));
  }
  // Two grid points closer than rounding (the fine grid's last and the coarse grid's first) would not be increasing.
  times.erase(std::unique(times.begin(), times.end(), [](double a, double b) { return !(b > a); }), times.end());
  return times;
}

}  // namespace emff::sim
