#include "emff/sizing/near_field_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "emff/physics/coil_triad.hpp"
#include "emff/physics/dipole.hpp"

namespace emff::sizing {
namespace {

using physics::CoilTriadPose;

constexpr int kSampledOrientations = 256;
constexpr double kRadius = 1.0;  // the errors depend on d/R only; dipole magnitudes cancel in the ratios

struct Pair {
  CoilTriadPose<double> a, b;
};

/// The pairs of an arrangement at unit separation direction x̂ and distance d (B at the origin, A at d x̂).
std::vector<Pair> pairs(CoilArrangement arrangement, double distance) {
  const Eigen::Vector3d centre_a(distance, 0.0, 0.0);
  std::vector<Pair> out;
  if (arrangement == CoilArrangement::kAxial) {
    // Coil 1 of each along x̂: identity attitudes, dipoles (μ, 0, 0) as at the trim.
    out.push_back({{Eigen::Matrix3d::Identity(), centre_a, {1.0, 0.0, 0.0}, kRadius},
                   {Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), {1.0, 0.0, 0.0}, kRadius}});
  } else if (arrangement == CoilArrangement::kEquatorial) {
    out.push_back({{Eigen::Matrix3d::Identity(), centre_a, {0.0, 0.0, 1.0}, kRadius},
                   {Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), {0.0, 0.0, 1.0}, kRadius}});
  } else {
    std::mt19937 engine(16);  // fixed: the same orientations at every separation
    std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
    std::normal_distribution<double> normal;
    for (int i = 0; i < kSampledOrientations; ++i) {
      auto attitude = [&] {
        // In sequence: a constructor's arguments are evaluated in an unspecified order (GCC and clang differ).
        const double roll = angle(engine), pitch = 0.5 * angle(engine), yaw = angle(engine);
        return physics::dcm_321(Eigen::Vector3d(roll, pitch, yaw));
      };
      auto direction = [&] {
        const double x = normal(engine), y = normal(engine), z = normal(engine);
        return Eigen::Vector3d(x, y, z).normalized();
      };
      const Eigen::Matrix3d dcm_a = attitude(), dcm_b = attitude();
      out.push_back({{dcm_a, centre_a, direction(), kRadius}, {dcm_b, Eigen::Vector3d::Zero(), direction(), kRadius}});
    }
  }
  return out;
}

FarFieldError error_at(CoilArrangement arrangement, double separation_over_radius,
                       const physics::CircleQuadrature& rule, const physics::CircleQuadrature& coarse) {
  const double d = separation_over_radius * kRadius;
  FarFieldError e;
  e.separation_over_radius = separation_over_radius;
  const double mu0_4pi = physics::kVacuumPermeability_T_m_per_A / (4.0 * std::numbers::pi);
  for (const Pair& p : pairs(arrangement, d)) {
    const physics::CoilLoads<double> exact = physics::coil_triad_loads(p.a, p.b, rule);
    const double estimate = (physics::coil_triad_loads(p.a, p.b, coarse).force_G_N - exact.force_G_N).norm();
    const Eigen::Vector3d dipole_a = p.a.dcm_G_body * p.a.dipole_body_Am2,
                          dipole_b = p.b.dcm_G_body * p.b.dipole_body_Am2;
    const Eigen::Vector3d offset = p.a.centre_G_m - p.b.centre_G_m;
    const double force_scale = 3.0 * mu0_4pi * dipole_a.norm() * dipole_b.norm() / std::pow(d, 4);
    const double torque_scale = mu0_4pi * dipole_a.norm() * dipole_b.norm() / std::pow(d, 3);
    const Eigen::Vector3d far_force = physics::far_field_force(dipole_a, dipole_b, offset);
    const Eigen::Vector3d far_torque = physics::far_field_torque(dipole_a, dipole_b, offset);
    // Relative to the far field's own load; orientations whose far-field load is under a quarter of its scale are
    // left out (there any small absolute difference is a large fraction of almost nothing).
    if (far_force.norm() >= 0.25 * force_scale) {
      e.force_error = std::max(e.force_error, (far_force - exact.force_G_N).norm() / far_force.norm());
    }
    if (far_torque.norm() >= 0.25 * torque_scale) {
      e.torque_error = std::max(e.torque_error, (far_torque - exact.torque_G_Nm).norm() / far_torque.norm());
    }
    // The half rule's difference bounds the full rule's error from above by far (exponential convergence).
    e.quadrature_error = std::max(e.quadrature_error, estimate / std::max(far_force.norm(), 1e-300));
  }
  return e;
}

}  // namespace

const char* to_string(CoilArrangement arrangement) {
  switch (arrangement) {
    case CoilArrangement::kAxial:
      return "axial";
    case CoilArrangement::kEquatorial:
      return "equatorial";
    case CoilArrangement::kWorstOfSampled:
      return "worst_of_256_orientations";
  }
  return "?";
}

std::vector<FarFieldError> far_field_errors(CoilArrangement arrangement,
                                            const std::vector<double>& separations_over_radius) {
  const physics::CircleQuadrature rule = physics::circle_trapezoid(64), coarse = physics::circle_trapezoid(32);
  std::vector<FarFieldError> out;
  for (double s : separations_over_radius) {
    if (!(std::isfinite(s) && s > 2.0)) {
      throw std::invalid_argument(fmt::format("far_field_errors: d/R = {} must exceed 2 (the coils would touch)", s));
    }
    out.push_back(error_at(arrangement, s, rule, coarse));
  }
  return out;
}

double separation_for_far_field_error(CoilArrangement arrangement, double fraction) {
  if (!(fraction > 0.0 && fraction < 1.0)) {
    throw std::invalid_argument(fmt::format("separation_for_far_field_error: {} is not in (0, 1)", fraction));
  }
  const physics::CircleQuadrature rule = physics::circle_trapezoid(64), coarse = physics::circle_trapezoid(32);
  auto error = [&](double s) { return error_at(arrangement, s, rule, coarse).force_error - fraction; };
  // Scan down from far away by factors of 1.25 until the error reaches the fraction, then bisect in log(d/R).
  double far = 1e4, near = far;
  while (error(near) < 0.0) {
    far = near;
    near /= 1.25;
    if (near < 2.05) {
      if (error(2.05) < 0.0) {
        throw std::invalid_argument(
            fmt::format("separation_for_far_field_error: the far field errs by less than {} down to 2.05 R", fraction));
      }
      near = 2.05;
      break;
    }
  }
  while (far / near - 1.0 > 1e-6) {
    const double middle = std::sqrt(far * near);
    (error(middle) < 0.0 ? far : near) = middle;
  }
  return std::sqrt(far * near);
}

}  // namespace emff::sizing
