// The closed-loop steps of `emff reproduce` (paper Sec. V): every design's runs from radial offsets and with an
// attitude error, the tilt with and without stored momentum, and the boundary scans beside their predictions.
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <deque>
#include <future>
#include <initializer_list>
#include <map>
#include <optional>
#include <stdexcept>

#include "emff/ensemble/parallel_for.hpp"
#include "emff/model/steady_spin.hpp"
#include "emff/reproduction/reference_values.hpp"
#include "emff/reproduction/steps.hpp"
#include "emff/sim/cancellation.hpp"

namespace emff::reproduction {

namespace {

/// "converged", "diverged at 89.2 s in alpha3_dot", "settled on an unstable equilibrium", ...
std::string verdict_text(const sim::Outcome& o) {
  switch (o.verdict) {
    case sim::Verdict::kDiverged:
    case sim::Verdict::kLimitExceeded:
      return fmt::format("{} at {:.4g} s ({})", sim::to_string(o.verdict), *o.diverged_at_s, o.cause->detail);
    case sim::Verdict::kUnstableEquilibrium:
      return "settled on an unstable equilibrium";
    default:
      return sim::to_string(o.verdict);
  }
}

/// "step_limit: CVODE ... (raise [simulation] max_steps_per_output ...)": the verdict and the solver's message.
std::string solver_cause(const sim::Outcome& o) {
  return fmt::format("{}: {}", sim::to_string(o.verdict), o.solver_message);
}

bool is_yaw(const std::string& dof) { return dof.rfind("alpha3", 0) == 0 || dof.rfind("beta3", 0) == 0; }

}  // namespace

std::shared_ptr<const sim::PairPlant> pair_plant(const Context& context, const model::TwoCraftModel& model,
                                                 const linear::Linearization& linearization,
                                                 const sim::PairClosedLoop::Gain& gain) {
  return pair_plant(context, model, linearization, gain, context.scenario.limits);
}

std::shared_ptr<const sim::PairPlant> pair_plant(const Context& context, const model::TwoCraftModel& model,
                                                 const linear::Linearization& linearization,
                                                 const sim::PairClosedLoop::Gain& gain,
                                                 const sim::ActuatorLimits& limits) {
  return std::make_shared<sim::PairPlant>(model, linearization, gain, limits, context.scenario.near_field_coils);
}

sim::InitialDeviation report_attitude_error() {
  sim::InitialDeviation d;
  d.values(model::kAlpha1) = 0.01;
  d.values(model::kBeta2) = -0.01;
  return d;
}

const RunRecord* RunsStep::find(const std::string& level, double offset, const std::string& start) const {
  for (const RunRecord& r : runs) {
    if (r.cost_level == level && r.offset_percent == offset && r.start == start) return &r;
  }
  return nullptr;
}

namespace {

/// Every design's runs from every offset of the scenario, from each of `starts` ("radial", "attitude"), on
/// `limits`. The runs are independent: they run on the context's threads, each into its own slot, and are gathered
/// in the order of the loops, so the records and failures are the same for any thread count. A run the solver
/// could not finish is kept (its series up to there are shown) and also named as a failure of `step_name`.
void run_offsets(const Context& context, const linear::Linearization& linearization,
                 const std::map<std::string, control::SteadySpinLqr>& designs, const sim::ActuatorLimits& limits,
                 std::initializer_list<const char*> starts, const std::string& step_name, std::vector<RunRecord>& runs,
                 std::vector<StepFailure>& failures) {
  const double r0 = context.scenario.parameters.radius_m;
  const sim::InitialDeviation attitude = report_attitude_error();
  struct Task {
    std::string level;
    std::shared_ptr<const sim::PairPlant> plant;
    double offset;
    std::string start;
    std::optional<sim::RunResult> result;
    std::string error;
  };
  std::vector<Task> tasks;
  for (const auto& [level, design] : designs) {
    std::shared_ptr<const sim::PairPlant> plant;
    try {
      plant = pair_plant(context, context.model, linearization, design.lqr.K, limits);
    } catch (const std::invalid_argument& e) {  // e.g. a trim beyond these limits: this design only
      failures.push_back({step_name, level, std::nullopt, "", e.what()});
      continue;
    }
    for (double offset : context.scenario.offsets_percent) {
      for (const std::string start : starts) tasks.push_back({level, plant, offset, start, std::nullopt, ""});
    }
  }
  std::vector<long> indices(tasks.size());
  for (std::size_t k = 0; k < tasks.size(); ++k) indices[k] = static_cast<long>(k);
  ensemble::parallel_for(indices, context.threads, [&](long index) {
    Task& t = tasks[static_cast<std::size_t>(index)];
    sim::RunOptions o = context.base;
    sim::InitialDeviation initial = sim::InitialDeviation::radial(t.offset / 100.0 * r0);
    if (t.start == "attitude") initial.values += attitude.values;
    o.start = initial.values;
    try {
      t.result = sim::run_closed_loop(*t.plant, o);
    } catch (const sim::Cancelled&) {
      throw;
    } catch (const std::exception& e) {  // this run only: the others still tell their story
      t.error = e.what();
    }
  });
  for (Task& t : tasks) {
    if (!t.result) {
      failures.push_back({step_name, t.level, t.offset, t.start, t.error});
      continue;
    }
    runs.push_back({t.level, t.offset, t.start, t.plant, std::move(*t.result)});
    if (const sim::Outcome& out = runs.back().result.outcome; out.solver_failed()) {
      failures.push_back({step_name, t.level, t.offset, t.start, solver_cause(out)});
    }
  }
}

}  // namespace

RunsStep runs_step(const Context& context, const linear::Linearization& linearization,
                   const std::map<std::string, control::SteadySpinLqr>& designs) {
  RunsStep step;
  run_offsets(context, linearization, designs, context.scenario.limits, {"radial", "attitude"}, "closed-loop runs",
              step.runs, step.failures);

  // The paper's claims of Sec. V, for its own design and for every level (the paper does not say which it used).
  // A run the solver could not finish (or that threw) decides nothing: its rows are "not computed", naming why.
  const std::string level = paper_level(context.scenario);
  auto unfinished = [&](const std::string& name, double offset) -> std::optional<std::string> {
    const RunRecord* r = step.find(name, offset, "radial");
    if (!r) return fmt::format("the {:g} % run of \"{}\" failed (see the failed steps)", offset, name);
    if (r->result.outcome.solver_failed()) {
      return fmt::format("the {:g} % run of \"{}\" could not be finished: {}", offset, name,
                         sim::to_string(r->result.outcome.verdict));
    }
    return std::nullopt;
  };
  if (designs.count(level)) {
    if (const auto why = unfinished(level, 10.0)) {
      for (const char* id : {"run10_converges", "run10_peak_dipole", "run10_peak_torque"}) {
        step.comparisons.push_back(not_computed(reference(id, level), *why));
      }
    } else {
      const sim::RunResult& r = step.find(level, 10.0, "radial")->result;
      step.comparisons.push_back(
          compare_claim(reference("run10_converges", level), verdict_text(r.outcome), r.outcome.converged()));
      step.comparisons.push_back(compare(reference("run10_peak_dipole", level), r.peaks.max_dipole_Am2));
      step.comparisons.push_back(compare(reference("run10_peak_torque", level), r.peaks.max_torque_Nm));
    }
  }
  const bool has35 = has_offset(context.scenario, 35.0), has40 = has_offset(context.scenario, 40.0);
  if (designs.count(level) && has35) {
    if (const auto why = unfinished(level, 35.0)) {
      step.comparisons.push_back(not_computed(reference("run35_converges", level), *why));
    } else {
      const sim::Outcome& o = step.find(level, 35.0, "radial")->result.outcome;
      step.comparisons.push_back(compare_claim(reference("run35_converges", level), verdict_text(o), o.converged()));
    }
  }
  if (designs.count(level) && has40) {
    if (const auto why = unfinished(level, 40.0)) {
      step.comparisons.push_back(not_computed(reference("run40_diverges", level), *why));
      step.comparisons.push_back(not_computed(reference("run40_failing_dof", level), *why));
    } else {
      const sim::Outcome& o = step.find(level, 40.0, "radial")->result.outcome;
      step.comparisons.push_back(compare_claim(reference("run40_diverges", level), verdict_text(o),
                                               sim::classify(o.verdict) == sim::VerdictClass::kFail));
      step.comparisons.push_back(
          compare_claim(reference("run40_failing_dof", level),
                        o.first_failing_bound.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.first_failing_bound),
                        is_yaw(o.first_failing_bound)));
    }
  }
  if (!has35 || !has40 || !has_offset(context.scenario, 10.0)) {
    return step;  // the Sec. V verdict rows need the paper's three offsets
  }
  for (const auto& [name, design] : designs) {
    std::optional<std::string> why;
    for (double offset : {10.0, 35.0, 40.0}) {
      if (!why) why = unfinished(name, offset);
    }
    if (why) {
      step.comparisons.push_back(not_computed(reference("sec5_verdicts_{level}", name), *why));
      continue;
    }
    const sim::Outcome& a = step.find(name, 10.0, "radial")->result.outcome;
    const sim::Outcome& b = step.find(name, 35.0, "radial")->result.outcome;
    const sim::Outcome& c = step.find(name, 40.0, "radial")->result.outcome;
    using sim::VerdictClass;
    const bool agrees = sim::classify(a.verdict) == VerdictClass::kPass &&
                        sim::classify(b.verdict) == VerdictClass::kPass &&
                        sim::classify(c.verdict) == VerdictClass::kFail;
    step.comparisons.push_back(
        compare_claim(reference("sec5_verdicts_{level}", name),
                      fmt::format("{} / {} / {}", verdict_text(a), verdict_text(b), verdict_text(c)), agrees));
  }
  return step;
}

PaperHardware paper_hardware() {
  PaperHardware h;
  h.coil.radius_m = 0.75;
  h.coil.turns = 600.0;
  h.coil.max_current_A = 100.0;
  return h;
}

SaturationStep saturation_step(const Context& context, const linear::Linearization& linearization,
                               const std::map<std::string, control::SteadySpinLqr>& designs) {
  SaturationStep step;
  const std::string level = paper_level(context.scenario);
  const PaperHardware hardware = paper_hardware();
  const std::optional<sizing::DipoleCapability> coil = sizing::dipole_capability(hardware.coil);
  step.limits.dipole_Am2 = coil->max_dipole_Am2;
  step.limits.dipole_limit_origin = coil->formula;
  step.limits.torque_Nm = hardware.motor_torque_Nm;
  step.dipole_formula = coil->formula;
  // A scenario whose steady spin needs more than these coils carry would be saturated before any offset: said so.
  const double trim_dipole_Am2 = std::abs(model::steady_spin(context.scenario.parameters).dipole_Am2);
  if (trim_dipole_Am2 > *step.limits.dipole_Am2) {
    const std::string cause = fmt::format(
        "the steady spin needs {:.4g} A·m² from coil 1 of each craft (Eq. 49), more than the paper's "
        "coils carry ({:.4g} A·m², {}): this scenario cannot be flown on the paper's hardware",
        trim_dipole_Am2, *step.limits.dipole_Am2, coil->formula);
    step.failures.push_back({"saturation", "", std::nullopt, "", cause});
    if (designs.count(level) && has_offset(context.scenario, 10.0)) {
      step.comparisons.push_back(not_computed(reference("run10_on_paper_hardware", level), cause));
    }
    return step;
  }
  run_offsets(context, linearization, designs, step.limits, {"radial"}, "saturation", step.runs, step.failures);
  if (!designs.count(level) || !has_offset(context.scenario, 10.0)) return step;
  const auto run = std::find_if(step.runs.begin(), step.runs.end(),
                                [&](const RunRecord& r) { return r.cost_level == level && r.offset_percent == 10.0; });
  const ReferenceValue& ref = reference("run10_on_paper_hardware", level);
  if (run == step.runs.end()) {
    step.comparisons.push_back(not_computed(ref, "the 10 % run on the paper's hardware failed (see the failed steps)"));
  } else if (run->result.outcome.solver_failed()) {
    step.comparisons.push_back(not_computed(ref, fmt::format("the 10 % run on the paper's hardware could not be "
                                                             "finished: {}",
                                                             solver_cause(run->result.outcome))));
  } else {
    double longest_s = 0.0;
    std::string longest = "none";
    for (const sim::LimitUse& u : run->result.limit_use) {
      if (u.time_beyond_s > longest_s) longest_s = u.time_beyond_s, longest = u.actuator;
    }
    const std::string ours =
        longest_s > 0.0
            ? fmt::format("{}; {} saturated longest, {:.3g} s", verdict_text(run->result.outcome), longest, longest_s)
            : fmt::format("{}; no actuator reached its limit", verdict_text(run->result.outcome));
    step.comparisons.push_back(compare_claim(ref, ours, run->result.outcome.converged()));
  }
  return step;
}

StiffeningStep stiffening_step(const Context& context, const linear::Linearization& linearization,
                               const control::SteadySpinLqr& design) {
  // The tilt on the scenario's model and on the same model with the other wheel_stores_momentum, each with its own
  // design at the same level, with the controller off (K = 0, u = u0) and on.
  StiffeningStep step;
  step.cost_level = design.cost_level;
  step.initial = report_attitude_error();
  model::TwoCraftParameters other_parameters = context.scenario.parameters;
  other_parameters.wheel_stores_momentum = !other_parameters.wheel_stores_momentum;
  const model::TwoCraftModel other(other_parameters);
  const linear::Linearization other_lin = linear::linearize_about_steady_spin(other, 0.0);
  const control::SteadySpinLqr other_design =
      control::design_steady_spin_lqr(other_lin, context.scenario.lqr, design.cost_level);
  struct Variant {
    const model::TwoCraftModel* model;
    const linear::Linearization* lin;
    const control::SteadySpinLqr* design;
  };
  // The four runs are independent: they run on the context's threads and are gathered in this order.
  struct Task {
    std::string momentum, loop_kind;
    const Variant* variant;
    double fastest_open = 0.0;
    std::complex<double> fastest_closed;
    std::shared_ptr<const sim::PairPlant> plant;
    std::optional<sim::RunResult> result;
  };
  const Variant variants[] = {Variant{&context.model, &linearization, &design},
                              Variant{&other, &other_lin, &other_design}};
  std::vector<Task> tasks;
  for (const Variant& v : variants) {
    const std::string momentum = v.model->parameters().wheel_stores_momentum ? "stored" : "lumped";
    const double fastest_open =
        Eigen::EigenSolver<Eigen::MatrixXd>(v.lin->A, false).eigenvalues().imag().cwiseAbs().maxCoeff();
    const Eigen::VectorXcd& closed = v.design->lqr.closed_loop_eigenvalues;
    Eigen::Index fastest = 0;
    closed.imag().cwiseAbs().maxCoeff(&fastest);
    for (const std::string loop_kind : {"open", "closed"}) {
      const bool feedback = loop_kind == "closed";
      tasks.push_back(
          {momentum, loop_kind, &v, fastest_open,
           std::complex<double>(closed(fastest).real(), std::abs(closed(fastest).imag())),
           pair_plant(context, *v.model, *v.lin,
                      feedback ? sim::PairClosedLoop::Gain(v.design->lqr.K) : sim::PairClosedLoop::Gain::Zero()),
           std::nullopt});
    }
  }
  std::vector<long> indices(tasks.size());
  for (std::size_t k = 0; k < tasks.size(); ++k) indices[k] = static_cast<long>(k);
  ensemble::parallel_for(indices, context.threads, [&](long index) {
    Task& t = tasks[static_cast<std::size_t>(index)];
    const bool feedback = t.loop_kind == "closed";
    sim::RunOptions o = context.base;
    o.start = step.initial.values;
    o.horizon_s = feedback ? 600.0 : 7200.0;  // open loop: before the radial divergence (e-folding 1146 s) shows
    o.initial_output_interval_s = 0.05;       // 30 samples per nutation period
    o.initial_output_until_s = 60.0;
    o.output_interval_s = feedback ? 5.0 : 20.0;
    t.result = sim::run_closed_loop(*t.plant, o);
  });
  for (Task& t : tasks) {
    step.runs.push_back({t.momentum, t.loop_kind, t.plant, std::move(*t.result), t.fastest_open, t.fastest_closed});
    if (const sim::Outcome& out = step.runs.back().result.outcome; out.solver_failed()) {
      step.failures.push_back({"gyroscopic stiffening", design.cost_level, 0.0, "attitude",
                               fmt::format("{} momentum, controller {}: {}", t.momentum,
                                           t.loop_kind == "closed" ? "on" : "off", solver_cause(out))});
    }
  }
  return step;
}

BoundaryStep boundary_step(const Context& context, const linear::Linearization& linearization,
                           const std::map<std::string, control::SteadySpinLqr>& designs) {
  BoundaryStep step;
  // The levels' scans run together, each spreading its batches of trials (the grid, each round of bisection) over
  // the threads: the step waits for its slowest level, not for their sum. A scan's trials do not depend on timing.
  std::map<std::string, std::future<sim::BoundaryScan>> started;
  for (const auto& [level, design] : designs) {
    const auto plant =
        step.plants.emplace(level, pair_plant(context, context.model, linearization, design.lqr.K)).first->second;
    started.emplace(level, std::async(std::launch::async, [&context, plant] {
                      sim::BoundaryScanOptions scan;
                      scan.precision_percent = context.boundary_precision_percent;
                      scan.run_tasks = ensemble::task_runner(context.threads);
                      return sim::scan_boundary(*plant, context.base, scan);
                    }));
  }
  for (const auto& [level, design] : designs) {
    try {
      const sim::BoundaryScan& b = step.scans.emplace(level, started.at(level).get()).first->second;
      // Trials the solver could not finish: one failure per design, at the first such offset, naming them all.
      std::vector<const sim::BoundaryTrial*> unfinished;
      for (const sim::BoundaryTrial& t : b.trials) {
        const bool solver_stopped = t.verdict == sim::Verdict::kStepLimit || t.verdict == sim::Verdict::kTimeLimit ||
                                    t.verdict == sim::Verdict::kSolverFailure;
        if (solver_stopped) unfinished.push_back(&t);
      }
      if (!unfinished.empty()) {
        std::string offsets;
        for (std::size_t i = 0; i < unfinished.size() && i < 8; ++i) {
          offsets += fmt::format("{}{:.4g} %", i ? ", " : "", unfinished[i]->offset_percent);
        }
        if (unfinished.size() > 8) offsets += ", …";
        step.failures.push_back(
            {"stability boundary", level, unfinished.front()->offset_percent, "radial",
             fmt::format("{} of {} trials could not be finished ({}); their verdicts are unresolved. The first: {}: {}",
                         unfinished.size(), b.trials.size(), offsets, sim::to_string(unfinished.front()->verdict),
                         unfinished.front()->solver_message)});
      }
      const bool in_bracket =
          b.critical_offset_percent && *b.critical_offset_percent >= 35.0 && *b.critical_offset_percent <= 40.0;
      std::string mechanism;
      if (!b.critical_offset_percent) {
        mechanism = b.fails_at_low_end
                        ? fmt::format("The loop already fails at the lowest offset scanned, {:g} %.", b.low_percent)
                        : fmt::format("Nothing fails outward up to {:g} %.", b.high_percent);
      } else {
        const sim::BoundaryTrial& f = *b.critical_failure;
        mechanism = f.diverged_at_s ? fmt::format("From {:.3g} % the loop fails at {:.4g} s: {}.", f.offset_percent,
                                                  *f.diverged_at_s, f.cause ? f.cause->detail : f.first_failing_bound)
                                    : fmt::format("From {:.3g} % the loop fails: {}.", f.offset_percent,
                                                  f.cause ? f.cause->detail : sim::to_string(f.verdict));
      }
      const std::optional<double> predicted =
          b.prediction ? b.prediction->first_unstable_outward_percent : std::optional<double>();
      const std::string modes = b.prediction && b.prediction->at_first_unstable
                                    ? sim::unstable_dofs(*b.prediction->at_first_unstable)
                                    : std::string();
      mechanism += predicted ? fmt::format(
                                   " The final RW-3 momentum (conservation) makes the equilibrium closed-loop "
                                   "unstable from {:.3g} % on, in {} (the out-of-plane stiffening is lost).",
                                   *predicted, modes)
                             : " The final equilibrium stays closed-loop stable over the whole range, so any failure "
                               "is a transient.";
      // An unfinished trial between 0 and the first failure (or the end of the scan) could have been the failure.
      const double decided_up_to = b.critical_bracket ? b.critical_bracket->above_percent : b.high_percent;
      const bool undecided = std::any_of(unfinished.begin(), unfinished.end(), [&](const sim::BoundaryTrial* t) {
        return t->offset_percent >= 0.0 && t->offset_percent <= decided_up_to;
      });
      if (undecided) {
        step.comparisons.push_back(not_computed(
            reference("boundary_{level}", level),
            fmt::format("trials the solver could not finish lie between 0 and {:.4g} %, so the critical offset is "
                        "not known (see the failed steps)",
                        decided_up_to)));
      } else {
        Comparison c = compare(reference("boundary_{level}", level), b.critical_offset_percent.value_or(NAN));
        c.status = in_bracket ? "pass" : "differs";
        c.note = mechanism;
        step.comparisons.push_back(c);
      }
    } catch (const sim::Cancelled&) {
      throw;
    } catch (const std::exception& e) {
      step.failures.push_back({"stability boundary", level, std::nullopt, "", e.what()});
      step.comparisons.push_back(not_computed(reference("boundary_{level}", level), e.what()));
    }
  }
  return step;
}

}  // namespace emff::reproduction
