#pragma once
/// Latin hypercube sampling (McKay, Beckman & Conover 1979) with the Monte Carlo run's determinism: sample i of n
/// places dispersion d in stratum π_d(i) of its n equal-probability strata, at a uniform point inside it, and maps that
/// probability through the distribution's inverse CDF. Each π_d is a pseudorandom permutation of 0 .. n − 1 computed
/// for one index at a time (a keyed Feistel network on the next even power of two, cycle-walked into [0, n)), so a
/// sample's values depend on (seed, n, i) alone, whichever thread or rank draws it, and nothing is stored per sample.
/// The estimate of a mean from n stratified draws converges faster than from n independent ones for any integrand
/// that is monotone in each dispersion (docs/ensembles.md, "Sampling").
#include <cstdint>

#include "emff/io/montecarlo_spec.hpp"

namespace emff::ensemble {

/// π(index) for the permutation of 0 .. count − 1 keyed by (seed, stream). Throws std::invalid_argument for count < 1
/// or an index outside [0, count).
long stratum_permutation(std::uint64_t seed, std::uint64_t stream, long count, long index);

/// Φ⁻¹(p) of the standard normal for p in (0, 1): Acklam's rational approximation (relative error 1.15e-9) refined by
/// one Halley step on Φ(x) − p with std::erfc, which brings it to the last few bits.
double inverse_standard_normal(double p);

/// The value of `dispersion` at probability u in [0, 1) of its distribution: low + (high − low) u for a uniform; the
/// normal truncated at ±truncate_sigma σ through Φ⁻¹(Φ(−k) + u (Φ(k) − Φ(−k))).
double quantile(const io::Dispersion& dispersion, double u);

}  // namespace emff::ensemble
