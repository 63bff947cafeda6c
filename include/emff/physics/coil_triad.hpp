#pragma once
/// Near-field electromagnetic loads between two craft's coils. Each craft carries three orthogonal,
/// co-centred circular coils of one radius R on its body axes; coil i's dipole μ_i = N_i I_i π R² (paper Eq. 19) is
/// the input the controller commands, so its ampere-turns are μ_i / (π R²). The field of a source coil is exact
/// (physics/circular_loop.hpp); the force and torque on a target coil are the Lorentz integrals over its wire,
///   F = ∮ (N I) dl × B,   T = ∮ (p − c) × ((N I) dl × B)   (torque about the target triad's centre c),
/// summed by Gauss–Legendre quadrature in the wire's angle (physics/gauss_legendre.hpp). Far apart, they tend to the
/// point-dipole loads of physics/dipole.hpp (paper Eqs. 21-26), the difference falling as (R/d)².
///
/// Templated on the scalar, so AutoDiff differentiates it exactly (physics/elliptic_integrals.hpp). Allocation-free
/// for fixed-size scalars: the rule is computed once, outside.
#include <cmath>
#include <type_traits>

#include "emff/physics/circular_loop.hpp"
#include "emff/physics/gauss_legendre.hpp"
#include "emff/physics/rotations.hpp"

namespace emff::physics {

/// Where a craft's coil triad is and what it carries, in global components.
template <class S>
struct CoilTriadPose {
  Matrix3<S> dcm_G_body;       ///< body → global; column i is coil i's axis
  Vector3<S> centre_G_m;       ///< the coils' common centre (the craft's centre of mass)
  Vector3<S> dipole_body_Am2;  ///< μ_i of coil i, body components (the paper's inputs μA1..μA3)
  double radius_m = 1.0;       ///< R, the same for the three coils
};

/// Loads on a target triad from a source triad's field, global components.
template <class S>
struct CoilLoads {
  Vector3<S> force_G_N;    ///< on the target
  Vector3<S> torque_G_Nm;  ///< on the target, about its centre
};

/// Whether a coil's dipole is exactly zero, derivatives included: only then may its field be skipped (an AutoDiff
/// dipole of value 0 still has a derivative with respect to the input).
template <class S>
bool is_idle_coil(const S& dipole_Am2) {
  if constexpr (std::is_floating_point_v<S>) {
    return dipole_Am2 == 0.0;
  } else {
    return dipole_Am2.value() == 0.0 && dipole_Am2.derivatives().isZero(0.0);
  }
}

/// The total field (T) of a triad's three coils at `point_G_m`.
template <class S>
Vector3<S> coil_triad_field(const CoilTriadPose<S>& triad, const Vector3<S>& point_G_m) {
  const double area = std::numbers::pi * triad.radius_m * triad.radius_m;
  const Vector3<S> local = triad.dcm_G_body.transpose() * (point_G_m - triad.centre_G_m);
  Vector3<S> field = Vector3<S>::Zero();
  for (int i = 0; i < 3; ++i) {
    if (is_idle_coil(triad.dipole_body_Am2(i))) continue;  // the trim's coils 2 and 3 carry nothing
    // Coil i's own frame: x along body axis i+1, y along i+2, z along its axis i (right-handed, cyclic).
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    const Vector3<S> point_coil(local(j), local(k), local(i));
    const Vector3<S> b = circular_loop_field<S>(triad.radius_m, S(triad.dipole_body_Am2(i) / area), point_coil);
    field += triad.dcm_G_body.col(j) * b.x() + triad.dcm_G_body.col(k) * b.y() + triad.dcm_G_body.col(i) * b.z();
  }
  return field;
}

/// Force and torque on `target`'s coils in `source`'s field, by the rule's quadrature over each target coil.
template <class S>
CoilLoads<S> coil_triad_loads(const CoilTriadPose<S>& target, const CoilTriadPose<S>& source,
                              const CircleQuadrature& rule) {
  const double radius = target.radius_m;
  const double area = std::numbers::pi * radius * radius;
  CoilLoads<S> loads{Vector3<S>::Zero(), Vector3<S>::Zero()};
  for (int i = 0; i < 3; ++i) {
    if (is_idle_coil(target.dipole_body_Am2(i))) continue;
    const S ampere_turns = target.dipole_body_Am2(i) / area;
    const Vector3<S> u = target.dcm_G_body.col((i + 1) % 3), v = target.dcm_G_body.col((i + 2) % 3);
    Vector3<S> force = Vector3<S>::Zero(), torque = Vector3<S>::Zero();
    for (int n = 0; n < rule.nodes(); ++n) {
      const double c = rule.cosines[n], s = rule.sines[n];
      const Vector3<S> arm = radius * (c * u + s * v);       // p − c
      const Vector3<S> tangent = radius * (-s * u + c * v);  // dp/dθ, counter-clockwise about the coil's axis
      const Vector3<S> field = coil_triad_field(source, Vector3<S>(target.centre_G_m + arm));
      const Vector3<S> d_force = rule.weights[n] * tangent.cross(field);
      force += d_force;
      torque += arm.cross(d_force);
    }
    loads.force_G_N += ampere_turns * force;
    loads.torque_G_Nm += ampere_turns * torque;
  }
  return loads;
}

/// The loads by the rule and by a rule of twice its order, and the difference: an estimate of the first rule's error
/// (the quadrature converges exponentially, so the doubled rule's own error is far smaller).
struct CoilLoadsEstimate {
  CoilLoads<double> loads;       ///< by `rule`
  double force_error_N = 0.0;    ///< |F(rule) − F(doubled rule)|
  double torque_error_Nm = 0.0;  ///< |T(rule) − T(doubled rule)|
};
inline CoilLoadsEstimate coil_triad_loads_with_error(const CoilTriadPose<double>& target,
                                                     const CoilTriadPose<double>& source, const CircleQuadrature& rule,
                                                     const CircleQuadrature& doubled_rule) {
  const CoilLoads<double> loads = coil_triad_loads(target, source, rule);
  const CoilLoads<double> finer = coil_triad_loads(target, source, doubled_rule);
  return {loads, (loads.force_G_N - finer.force_G_N).norm(), (loads.torque_G_Nm - finer.torque_G_Nm).norm()};
}

/// The interaction energy of the two triads at constant currents, W = −Σ_ij (NI)_i (NI)_j M_ij (J), from the vector
/// potential's flux ∮ A · dl (not from the field): with the currents held, F = −∇W and T = −∂W/∂(rotation), which the
/// tests check against coil_triad_loads. Double only.
inline double coil_triad_interaction_energy(const CoilTriadPose<double>& target, const CoilTriadPose<double>& source,
                                            const CircleQuadrature& rule) {
  const double radius = target.radius_m, area = std::numbers::pi * radius * radius;
  const double source_area = std::numbers::pi * source.radius_m * source.radius_m;
  double flux_linkage = 0.0;  // Σ_i (NI)_i ∮_i A_source · dl
  for (int i = 0; i < 3; ++i) {
    if (target.dipole_body_Am2(i) == 0.0) continue;
    const Eigen::Vector3d u = target.dcm_G_body.col((i + 1) % 3), v = target.dcm_G_body.col((i + 2) % 3);
    double circulation = 0.0;
    for (int n = 0; n < rule.nodes(); ++n) {
      const double c = rule.cosines[n], s = rule.sines[n];
      const Eigen::Vector3d point = target.centre_G_m + radius * (c * u + s * v);
      const Eigen::Vector3d tangent = radius * (-s * u + c * v);
      const Eigen::Vector3d local = source.dcm_G_body.transpose() * (point - source.centre_G_m);
      for (int j = 0; j < 3; ++j) {
        if (source.dipole_body_Am2(j) == 0.0) continue;
        const int a = (j + 1) % 3, b = (j + 2) % 3;
        const Eigen::Vector3d potential = circular_loop_vector_potential(
            source.radius_m, source.dipole_body_Am2(j) / source_area, Eigen::Vector3d(local(a), local(b), local(j)));
        const Eigen::Vector3d potential_G = source.dcm_G_body.col(a) * potential.x() +
                                            source.dcm_G_body.col(b) * potential.y() +
                                            source.dcm_G_body.col(j) * potential.z();
        circulation += rule.weights[n] * potential_G.dot(tangent);
      }
    }
    flux_linkage += target.dipole_body_Am2(i) / area * circulation;
  }
  return -flux_linkage;
}

}  // namespace emff::physics
