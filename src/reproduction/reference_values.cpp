// The paper's numbers (Elias, Kwon, Sedwick & Miller, JGCD 2007; ../shared/paper/NOTES.md for the reading of the
// damaged Table 2): one table, the only place they are written.
#include "emff/reproduction/reference_values.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace emff::reproduction {

namespace {

using K = ComparisonKind;
using S = Section;

constexpr const char* kInputNote = "An input: differs only if the scenario changed it.";

std::vector<ReferenceValue> make_table() {
  const double rev_per_2h = 2.0 * std::numbers::pi / 7200.0;
  return {
      // Parameters: the paper's inputs (Tables 2-4, the offsets of Sec. V), echoed beside the scenario's.
      {"table2_r0", S::kParameters, K::kInput, "nominal array radius r0", "m", 7.5, "7.5 m", "Table 2", Rule::kRelative,
       1e-12, kInputNote},
      {"table2_mA", S::kParameters, K::kInput, "spacecraft mass m_A", "kg", 600.0, "600 kg", "Table 2", Rule::kRelative,
       1e-12, kInputNote},
      {"table2_mD", S::kParameters, K::kInput, "reaction wheel mass m_D", "kg", 8.9, "8.9 kg", "Table 2",
       Rule::kRelative, 1e-12, kInputNote},
      {"table2_I3A", S::kParameters, K::kInput, "spacecraft inertia about z, I3A", "kg·m²", 10.0, "10 kg·m²", "Table 2",
       Rule::kRelative, 1e-12, kInputNote},
      {"table2_I1A", S::kParameters, K::kInput, "spacecraft inertia about the radial axis, I1A = I2A", "kg·m²", 7.0,
       "7 kg·m²", "Table 2", Rule::kRelative, 1e-12, kInputNote},
      {"table2_I3D", S::kParameters, K::kInput, "wheel inertia about z, I3D", "kg·m²", 0.1, "0.1 kg·m²", "Table 2",
       Rule::kRelative, 1e-12, kInputNote},
      {"table2_I1D", S::kParameters, K::kInput, "wheel inertia about the radial axis, I1D = I2D", "kg·m²", 0.08,
       "0.08 kg·m²", "Table 2", Rule::kRelative, 1e-12, kInputNote},
      {"table2_spin", S::kParameters, K::kInput, "nominal array spin rate (1 rev / 2 h)", "rad/s", rev_per_2h,
       "1 rev / 2 h", "Table 2", Rule::kRelative, 1e-12, kInputNote},
      {"table3_weights", S::kParameters, K::kInput, "state penalties", "", std::nullopt, "Table 3", "Table 3",
       Rule::kClaim, std::nullopt, kInputNote},
      {"table4_weights", S::kParameters, K::kInput, "\"reasonable\" actuator penalties", "", std::nullopt, "Table 4",
       "Table 4", Rule::kClaim, std::nullopt, kInputNote},
      {"offset_10pct_m", S::kParameters, K::kInput, "10 % radial offset in metres", "m", 0.75, "0.75 m", "Sec. V",
       Rule::kRelative, 1e-12, kInputNote},
      {"offset_35pct_m", S::kParameters, K::kInput, "35 % radial offset in metres", "m", 2.6, "~2.6 m", "Sec. V",
       Rule::kRelative, 0.05, "An input; the paper rounds 2.625 m to ~2.6 m."},
      // Trim: the paper's closed forms evaluated for the scenario against the trim code, which implements the same
      // formulas (Eqs. 49 and 56): they check the plumbing, not the physics.
      {"eq49_dipole", S::kTrim, K::kIdentity, "nominal dipole μA1,0 = μB1,0", "A·m²", std::nullopt,
       "Eq. 49 evaluated for the scenario", "Eq. 49", Rule::kRelative, 1e-12,
       "The trim code implements Eq. 49 itself; the force balance of Eq. 48 is tested through the dipole law in "
       "tests/model."},
      {"eq56_wheel_rate", S::kTrim, K::kIdentity, "RW-3 rate δ̇3,0 = ε̇3,0", "rad/s", std::nullopt,
       "Eq. 56 evaluated for the scenario", "Eq. 56", Rule::kRelative, 1e-12,
       "The trim code implements Eq. 56 itself; zero total angular momentum is tested in tests/model."},
      // Open-loop spectrum: the paper's closed forms against the eigenvalues of emff's AutoDiff linearization.
      {"eq73_unstable", S::kOpenLoop, K::kIndependent, "unstable real eigenvalue λ15", "1/s", std::nullopt,
       "Eq. 73 evaluated for the scenario", "Eq. 73", Rule::kRelative, 1e-8, ""},
      {"eq74_oscillation", S::kOpenLoop, K::kIndependent, "in-plane oscillation |λ17|", "rad/s", std::nullopt,
       "Eq. 74 evaluated for the scenario", "Eq. 74", Rule::kRelative, 1e-8, ""},
      {"eq72_as_printed", S::kOpenLoop, K::kIndependent, "differential yaw |λ13| (Eq. 72 as printed, I2A)", "rad/s",
       std::nullopt, "Eq. 72 evaluated for the scenario", "Eq. 72", Rule::kRelative, 1e-8,
       "Eq. 72 prints I2A; the mode is yaw α3 − β3, whose inertia is I3A: with I3A the closed form matches to 1e-8 "
       "(docs/derivation.md §7)."},
      {"eq72_corrected", S::kOpenLoop, K::kIndependent, "differential yaw |λ13| (Eq. 72 with I3A)", "rad/s",
       std::nullopt, "Eq. 72 with the inertia corrected", "Eq. 72, docs/derivation.md §7", Rule::kRelative, 1e-8, ""},
      {"spectrum_shape", S::kOpenLoop, K::kIndependent, "eigenvalue classes (origin, unstable, stable, imaginary)", "",
       std::nullopt, "2, 1, 1, 14", "Sec. IV.A, Fig. 4", Rule::kClaim, std::nullopt, ""},
      // Controllability.
      {"eq76_rank", S::kControllability, K::kIndependent, "rank of the controllability matrix", "", 18.0, "18",
       "Eq. 76", Rule::kRelative, 0.0,
       "Rank of the physically scaled, column-normalized matrix; PBH confirms every eigenvalue."},
      // LQR designs.
      {"closed_loop_stable_{level}", S::kLqr, K::kIndependent, "closed loop \"{level}\" stable (slowest Re λ, 1/s)", "",
       std::nullopt, "stable (Fig. 5)", "Sec. IV.D, Fig. 5", Rule::kClaim, std::nullopt, ""},
      {"riccati_residual_{level}", S::kLqr, K::kOwnBar, "relative Riccati residual \"{level}\"", "", std::nullopt,
       "≤ 1e-10 (emff's bar)", "not in the paper", Rule::kClaim, std::nullopt,
       "The paper reports no residual; the bar is emff's."},
      // Closed-loop runs (Sec. V).
      {"run10_converges", S::kRuns, K::kIndependent, "10 % (0.75 m) run converges ({level})", "", std::nullopt,
       "converges (Fig. 6)", "Sec. V, Fig. 6", Rule::kClaim, std::nullopt, ""},
      {"run10_peak_dipole", S::kRuns, K::kIndependent, "peak |dipole|, 10 % run ({level})", "A·m²", 1e5,
       "~1e5 (Sec. V, Fig. 7)", "Sec. V, Fig. 7", Rule::kOrderOfMagnitude, std::nullopt,
       "Order of magnitude: pass when within a factor √10 of 1e5. The peak is taken over the dense output of every "
       "integrator step, not over output samples."},
      {"run10_peak_torque", S::kRuns, K::kIndependent, "peak |wheel torque|, 10 % run ({level})", "N·m", 0.14,
       "~0.14 (Sec. V: wheels with ~140 mN·m exist)", "Sec. V", Rule::kOrderOfMagnitude, std::nullopt,
       "Order of magnitude: the paper quotes the capability of existing wheels."},
      {"run35_converges", S::kRuns, K::kIndependent, "35 % (~2.6 m) run converges ({level})", "", std::nullopt,
       "converges (Fig. 8)", "Sec. V, Fig. 8", Rule::kClaim, std::nullopt,
       "This design fails by a transient, not by its final equilibrium: the feedback lowers the radial dipoles toward "
       "zero as the craft fall back, with them the yaw authority of the transverse coils, and the expensive RW-3 "
       "torque cannot hold α3, β3 (docs/simulation.md). The boundary table gives every design's critical offset."},
      {"run40_diverges", S::kRuns, K::kIndependent, "40 % run goes unstable ({level})", "", std::nullopt,
       "unstable (Fig. 10)", "Sec. V, Fig. 10", Rule::kClaim, std::nullopt, ""},
      {"run40_failing_dof", S::kRuns, K::kIndependent, "first failing DOF, 40 % run ({level})", "", std::nullopt,
       "Δα3 and Δβ3", "Sec. V, Figs. 10-11", Rule::kClaim, std::nullopt,
       "A and B run away together; the bound crossed first is reported (a rate bound crosses before the angle's)."},
      {"sec5_verdicts_{level}", S::kRuns, K::kIndependent, "verdicts at 10 % / 35 % / 40 % (\"{level}\", radial start)",
       "", std::nullopt, "converges / converges / unstable (Figs. 6-11)", "Sec. V", Rule::kClaim, std::nullopt,
       "Every run starts with the seeded perturbation, and converged requires the equilibrium it ends on to be "
       "closed-loop stable (docs/simulation.md)."},
      // Saturation: the paper's judgement of its signals (Sec. V) tested by flying the run on that hardware.
      {"run10_on_paper_hardware", S::kSaturation, K::kIndependent,
       "10 % run ({level}) with its coils and wheel motors limited to the paper's hardware", "", std::nullopt,
       "the actuator signals are of reasonable magnitude for 1e5 A·m² coils and 140 mN·m wheels", "Sec. V, Fig. 7",
       Rule::kClaim, std::nullopt,
       "Pass when the run converges with every coil clamped at N I π R² (600 turns, 100 A, R = 0.75 m) and every "
       "wheel motor at 0.14 N·m; the saturation table gives each actuator's ideal peak demand and time at its limit."},
      // The independent N-craft model (not in the paper: the paper's numbers from emff's second formulation).
      {"n_craft_eq73", S::kNCraft, K::kIndependent, "unstable eigenvalue of the N-craft model (rotating frame)", "1/s",
       std::nullopt, "Eq. 73 evaluated for the scenario", "Eq. 73", Rule::kRelative, 1e-8, ""},
      {"n_craft_eq74", S::kNCraft, K::kIndependent, "in-plane oscillation of the N-craft model", "rad/s", std::nullopt,
       "Eq. 74 evaluated for the scenario", "Eq. 74", Rule::kRelative, 1e-8, ""},
      {"n_craft_extra_modes", S::kNCraft, K::kIndependent, "eigenvalues at 0, +iφ̇0, −iφ̇0 (N-craft model, 26 states)",
       "", std::nullopt,
       "6, 4, 4: the paper's 2, 2, 2 plus the RW-3 rates (0, 0) and the free centre of mass (0, 0, ±iφ̇0 twice)",
       "Eq. 71 and docs/n-craft-model.md §4", Rule::kClaim, std::nullopt,
       "The paper's linearization embeds exactly in the N-craft model's; the rest is the centre of mass, which the "
       "paper fixes (docs/n-craft-model.md §4)."},
      {"n_craft_run10", S::kNCraft, K::kIndependent,
       "10 % run ({level}) on the N-craft model: max scaled difference from the paper model, at rtol and rtol/100", "",
       std::nullopt, "≤ 1e-6 and shrinking with the tolerance", "docs/n-craft-model.md", Rule::kClaim, std::nullopt,
       ""},
      // Stability boundary (Sec. V).
      {"boundary_{level}", S::kBoundary, K::kIndependent, "critical radial offset (\"{level}\")", "%", 37.5,
       "between 35 % (stable) and 40 % (unstable)", "Sec. V, Figs. 8-11", Rule::kRelative, 2.5 / 37.5, ""},
      // Coil sizing (Sec. VI).
      {"coil_43m", S::kCoil, K::kIndependent, "separation for 10 mN, 1 m × 30 kg coils, today's wire", "m", 43.0,
       "43 m (Sec. VI)", "Sec. VI, Fig. 12a", Rule::kRelative, 0.5 / 43.0, "The paper rounds to the metre."},
      {"coil_77m", S::kCoil, K::kIndependent, "same with 3× better wire", "m", 77.0, "≈ 77 m, read off Fig. 12b",
       "Sec. VI, Fig. 12b", Rule::kRelative, 0.05,
       "Eq. 83 gives d ∝ √(Ic/ρc): 43.45 × √3; the paper's value is read off a log plot."},
      {"coil_1e5", S::kCoil, K::kIdentity, "dipole of 100 A × 600 turns, 0.75 m coil", "A·m²", 1e5, "~1e5 (Sec. V)",
       "Sec. V", Rule::kRelative, 0.5, "Eq. 19, μ = n i π R², one line of arithmetic; \"~\" read as within 50 %."},
  };
}

std::string with_level(std::string text, const std::string& level) {
  const std::string placeholder = "{level}";
  for (auto at = text.find(placeholder); at != std::string::npos; at = text.find(placeholder)) {
    text.replace(at, placeholder.size(), level);
  }
  return text;
}

Comparison row(const ReferenceValue& ref) {
  Comparison c;
  c.id = ref.id;
  c.section = ref.section;
  c.kind = ref.kind;
  c.quantity = ref.quantity;
  c.unit = ref.unit;
  c.paper = ref.value;
  c.paper_text = ref.text;
  c.provenance = ref.provenance;
  c.rule = ref.rule == Rule::kRelative           ? "relative"
           : ref.rule == Rule::kOrderOfMagnitude ? "order_of_magnitude"
                                                 : "claim";
  c.tolerance = ref.rule == Rule::kRelative ? ref.tolerance : std::nullopt;
  c.note = ref.note;
  return c;
}

}  // namespace

const std::vector<ReferenceValue>& reference_values() {
  static const std::vector<ReferenceValue> table = make_table();
  return table;
}

ReferenceValue reference(std::string_view id, const std::string& level) {
  for (const ReferenceValue& r : reference_values()) {
    if (r.id == id) {
      ReferenceValue out = r;
      out.id = with_level(out.id, level);
      out.quantity = with_level(out.quantity, level);
      return out;
    }
  }
  throw std::logic_error(fmt::format("no reference value \"{}\"", id));
}

Comparison compare(const ReferenceValue& ref, double ours, std::optional<double> paper, const std::string& note) {
  Comparison c = row(ref);
  if (paper) c.paper = paper;
  c.ours = std::isfinite(ours) ? nlohmann::json(ours) : nlohmann::json(nullptr);
  bool pass = false;
  if (c.paper && std::isfinite(ours)) {
    pass = ref.rule == Rule::kOrderOfMagnitude
               ? *c.paper > 0 && ours > 0 && std::abs(std::log10(ours / *c.paper)) < 0.5
               : std::abs(ours - *c.paper) <= ref.tolerance.value_or(0.0) * std::abs(*c.paper);
  }
  c.status = pass ? "pass" : "differs";
  if (!note.empty()) c.note = note;
  return c;
}

Comparison compare_claim(const ReferenceValue& ref, nlohmann::json ours, bool agrees, const std::string& note) {
  Comparison c = row(ref);
  c.ours = std::move(ours);
  c.status = agrees ? "pass" : "differs";
  if (!note.empty()) c.note = note;
  return c;
}

Comparison not_computed(const ReferenceValue& ref, const std::string& cause) {
  Comparison c = row(ref);
  c.ours = nullptr;
  c.status = "not computed";
  c.note = cause;
  return c;
}

}  // namespace emff::reproduction
