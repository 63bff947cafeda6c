#pragma once
/// The complete elliptic integrals K(k) and E(k) for double and for Eigen's forward AutoDiff scalars, so that the
/// near-field coil model (physics/circular_loop.hpp, physics/coil_triad.hpp) is differentiated exactly like the
/// far-field one. The values come from the standard library (std::comp_ellint_1, std::comp_ellint_2, which take the
/// modulus k, not the parameter k²); the derivatives are the textbook ones (DLMF 19.4.1):
///   dK/dk = E / (k (1 − k²)) − K / k,   dE/dk = (E − K) / k.
/// Both are 0/0 at k = 0; the callers never evaluate there (the loop field expands about the axis instead).
#include <cmath>
#include <type_traits>
#include <utility>

namespace emff::physics {

/// {K(k), E(k)} for 0 < k < 1 (the modulus).
template <class S>
std::pair<S, S> complete_elliptic_integrals(const S& modulus) {
  if constexpr (std::is_floating_point_v<S>) {
    return {std::comp_ellint_1(modulus), std::comp_ellint_2(modulus)};
  } else {
    const double k = modulus.value();
    const double big_k = std::comp_ellint_1(k), big_e = std::comp_ellint_2(k);
    const double dk_dk = big_e / (k * (1.0 - k * k)) - big_k / k;
    const double de_dk = (big_e - big_k) / k;
    return {S(big_k, dk_dk * modulus.derivatives()), S(big_e, de_dk * modulus.derivatives())};
  }
}

}  // namespace emff::physics
