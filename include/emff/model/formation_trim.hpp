#pragma once
/// Steady-spin relative equilibria of N free spacecraft (docs/n-craft-control.md §1): the array spins
/// rigidly at Ω about the inertial axis 3 through its centre of mass, every craft fixed in the spinning frame G.
///
/// - **Forces.** Craft i needs the centripetal force F_i = −m_i Ω² ρ_i⊥ (ρ_i from the centre of mass, ⊥ the part
///   in the spin plane). The far-field dipole forces are bilinear in the 3N dipoles and sum to zero identically
///   (Newton's third law), so there are 3(N − 1) independent equations in 3N unknowns. The solution is not unique
///   (for two craft, μ_A ‖ μ_B along the line with |μ_A| |μ_B| fixed is a whole family).
/// - **The choice: least norm.** emff returns the dipoles of least total norm Σ|μ_i|² that meet the forces, and whose
///   torques each craft's wheels can balance (below; a torque about an axis with only a momentum-storing wheel
///   cannot be, for the spin axis is then along it): a local
///   minimizer found by Newton's method on the optimality (KKT) conditions from several deterministic starts, the
///   smallest kept. For the paper's pair it is the paper's trim (Eq. 49: both coils along the line, equal). Least
///   norm is the least coil current, so the least ohmic power for normal-conducting coils and the most margin below
///   a dipole limit. It is a local minimum (checked: the reduced Hessian is positive definite); a lower one missed
///   by every start cannot be excluded, and the result says how many starts reached it.
/// - **Torques and wheels.** The dipoles also exert torques T_i. Each craft keeps its nominal attitude in G (body
///   rate ω = C_BG Ω e3) when T_i − T_m,i = ω × (J ω + h_i) (the gyrostat's Euler equation at rest in G), with
///   h_i the momentum of its momentum-storing wheels (whose motors are then idle) and T_m,i the motor torques of
///   its torque-source wheels. The wheel momenta are the solution nearest the rule's target: by default each
///   craft's wheels cancel its own share of the angular momentum (orbit and body), as the paper's RW-3 does
///   (Eqs. 55–57); or the wheels rest relative to their bodies.
#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

#include "emff/model/n_craft_model.hpp"

namespace emff::model {

/// What the momentum-storing wheels hold on the steady spin (the part the torque balance leaves free).
enum class WheelMomentumRule {
  kCancelOwnShare,      ///< each craft's total angular momentum about the centre of mass is zero (paper Eqs. 55–57)
  kRestRelativeToBody,  ///< every wheel at rest relative to its body (Ω_w = 0): the array keeps its momentum
};

/// Which of the dipoles that hold the array to design on.
enum class TrimChoice {
  kLeastNorm,         ///< the least Σ|μ_i|² (the default)
  kMostControllable,  ///< of the local minima the search found, the one whose linearization's weakest PBH margin
                      ///< over the modes that need control is largest (least norm on a tie)
};

struct FormationTrimRequest {
  std::vector<FreeCraftParameters> craft;
  /// Positions at t = 0, when G and the inertial frame coincide (m). Any origin: they are taken relative to their
  /// centre of mass, and the shift is reported.
  std::vector<Eigen::Vector3d> positions_m;
  /// Nominal attitude of each craft in G, body → G, unit quaternions [w x y z]; empty: every body aligned with G.
  std::vector<Eigen::Vector4d> attitudes_GB;
  double spin_rate_rad_s = 0.0;  ///< nonzero; positive is counterclockwise about axis 3
  /// The craft's names, for messages (empty: "spacecraft 1", "spacecraft 2", ...).
  std::vector<std::string> names;
  /// Dipoles chosen by the caller (G components, one per craft): no search; they must meet the forces (to 1e-9 of
  /// the largest) and their torques the wheels' balance, or the request is refused. Empty: the least-norm search.
  std::vector<Eigen::Vector3d> dipoles_G_Am2;
  /// Which trim of the family sim::design_formation designs on (trim_formation itself always returns least norm).
  TrimChoice choice = TrimChoice::kLeastNorm;
  WheelMomentumRule wheel_momentum = WheelMomentumRule::kCancelOwnShare;
};

/// No steady spin exists for the request, or none was found; the message names why.
class FormationTrimError : public std::domain_error {
 public:
  explicit FormationTrimError(const std::string& what) : std::domain_error(what) {}
};

struct FormationTrim {
  double spin_rate_rad_s = 0.0;
  Eigen::Vector3d centre_of_mass_shift_m = Eigen::Vector3d::Zero();  ///< subtracted from the given positions
  std::vector<Eigen::Vector3d> positions_m;                          ///< from the centre of mass, G components
  std::vector<Eigen::Vector3d> required_force_N;                     ///< −m Ω² ρ⊥, G components
  std::vector<Eigen::Vector3d> dipole_G_Am2;                         ///< G components
  std::vector<Eigen::Vector3d> dipole_B_Am2;                         ///< body components (the inputs)
  std::vector<Eigen::Vector3d> torque_G_Nm;           ///< electromagnetic torque on each craft, G components
  std::vector<Eigen::Vector3d> wheel_momentum_B_Nms;  ///< I_w (ω + Ω_w) of each storing wheel (0 for sources)
  std::vector<Eigen::Vector3d> wheel_rate_rad_s;      ///< relative to the body (0 for torque sources)
  std::vector<Eigen::Vector3d> motor_torque_Nm;       ///< on each wheel (nonzero only for torque sources)
  Eigen::VectorXd state;                              ///< the 16N nominal state at t = 0
  Eigen::VectorXd input;                              ///< the 6N nominal inputs (constant: every craft is fixed in G)
  double dipole_norm_Am2 = 0.0;                       ///< √Σ|μ_i|², the quantity minimized
  double force_residual = 0.0;                        ///< max_i |F_i − required| / max_i |required|
  double torque_residual = 0.0;  ///< max_i |Euler residual| / max(gross dipole torque, J Ω²), the attitude balance
  Eigen::Vector3d total_angular_momentum_Nms = Eigen::Vector3d::Zero();  ///< about the centre of mass
  int starts = 0;                                                        ///< deterministic starts of the search
  int starts_converged = 0;   ///< starts that reached a feasible local minimum
  int starts_at_minimum = 0;  ///< of those, how many reached the one returned (within 1e-6 of its norm)
  /// The other local minima the search found, by increasing norm (one per distinct norm), as G dipoles: the
  /// candidates TrimChoice::kMostControllable tries. Empty for given dipoles.
  std::vector<std::vector<Eigen::Vector3d>> other_minima_G_Am2;
  std::string dipole_choice = "least norm";  ///< how the dipoles were chosen, for people
  /// Dimension of the family of dipoles that hold the array near the chosen ones: 3N minus the rank of the trim
  /// equations' Jacobian there (forces and the torques the wheels cannot balance). 0: an isolated trim; −1: not
  /// computed (given dipoles).
  int family_dimension = -1;

  /// The nominal state at time t: the t = 0 state turned about axis 3 by Ω t (a rigid rotation).
  [[nodiscard]] Eigen::VectorXd state_at(double time_s) const;
};

/// Solves for the steady spin. Throws std::invalid_argument for a malformed request (sizes, zero spin, craft closer
/// than 1e-6 of the array's size) and FormationTrimError when no dipoles meet the forces (naming the smallest residual
/// reached) or the torques cannot be balanced by the craft's wheels (naming the craft and axis).
FormationTrim trim_formation(const FormationTrimRequest& request);

}  // namespace emff::model
