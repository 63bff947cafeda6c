#pragma once
/// Open-loop analysis of the steady spin (Sec. IV.A-B): linearization, spectrum with mode classes, and
/// controllability in physically scaled coordinates.
#include "emff/linear/controllability.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/linear/modal_analysis.hpp"
#include "emff/linear/physical_scales.hpp"

namespace emff::linear {

struct OpenLoopAnalysis {
  Linearization linearization;
  PhysicalScales scales;
  ModalAnalysis modes;                    ///< of the 18-state A (Eq. 67)
  ControllabilityReport controllability;  ///< of (A, B) scaled by `scales` (Eq. 75-76)
};

/// PBH and rank tolerances used by analyze_open_loop (relative, in scaled coordinates).
inline constexpr double kOpenLoopPbhTolerance = 1e-10;
inline constexpr double kOpenLoopRankTolerance = 1e-10;

OpenLoopAnalysis analyze_open_loop(const model::TwoCraftModel& model);

/// The 9 DOF names of the paper's state (r, phi, …, beta3).
std::vector<std::string> paper_dof_names();

}  // namespace emff::linear
