#pragma once
/// One spacecraft's kinematic state with its attitude as a direction cosine matrix: the common form through which the
/// coordinate maps between the paper's model, the N-craft model and rotating-frame deviations pass. A DCM has no
/// quaternion sign ambiguity and every map to and from it is smooth, so the maps can be differentiated by AutoDiff.
#include <Eigen/Core>

#include "emff/model/n_craft_model.hpp"
#include "emff/physics/rotations.hpp"

namespace emff::model {

template <class S>
struct CraftKinematics {
  physics::Vector3<S> position_N_m;       ///< inertial position
  physics::Vector3<S> velocity_N_m_s;     ///< inertial velocity
  physics::Matrix3<S> C_NB;               ///< body → inertial
  physics::Vector3<S> body_rate_B_rad_s;  ///< ω, body components
  physics::Vector3<S> wheel_rate_rad_s;   ///< wheel rates relative to the body, one per body axis
};

/// Craft `index` of an N-craft state vector (16 entries per craft, NCraftModel's layout).
template <class S>
CraftKinematics<S> craft_kinematics(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x, int index) {
  using L = CraftStateLayout;
  const int o = L::start(index);
  CraftKinematics<S> k;
  k.position_N_m = x.template segment<3>(o + L::kPosition);
  k.velocity_N_m_s = x.template segment<3>(o + L::kVelocity);
  k.C_NB = dcm_from_quaternion<S>(Eigen::Matrix<S, 4, 1>(x.template segment<4>(o + L::kQuaternion)));
  k.body_rate_B_rad_s = x.template segment<3>(o + L::kBodyRate);
  k.wheel_rate_rad_s = x.template segment<3>(o + L::kWheelRate);
  return k;
}

}  // namespace emff::model
