#pragma once
/// JSON views of emff results, under stable keys.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/io/montecarlo_spec.hpp"
#include "emff/linear/open_loop.hpp"
#include "emff/sim/cvode_integrator.hpp"

namespace emff::io {

/// Row-major nested arrays.
nlohmann::json matrix_to_json(const Eigen::MatrixXd& m);
/// v, or null when v is not finite (JSON has no NaN or infinity).
nlohmann::json finite_or_null(double v);
/// v, or null when unset.
nlohmann::json optional_number_json(const std::optional<double>& v);
/// s, or null when empty.
nlohmann::json optional_text_json(const std::string& s);
/// The vector as a JSON array of numbers.
nlohmann::json vector_to_json(const Eigen::VectorXd& v);
/// List of [re, im].
nlohmann::json eigenvalues_to_json(const std::vector<std::complex<double>>& values);

/// `emff analyze --json`: nominal, A, B, eigenvalues, modes, controllability.
nlohmann::json open_loop_to_json(const linear::OpenLoopAnalysis& analysis);

/// `emff design --json`: cost_level, K (12×18), P, closed_loop_eigenvalues, riccati_relative_residual, ...
nlohmann::json lqr_design_to_json(const control::SteadySpinLqr& design);

/// [montecarlo.dispersions] as a list of {key, distribution, mean, sigma, truncate_sigma} or {key, distribution, low,
/// high}, in declared order.
nlohmann::json dispersions_to_json(const MonteCarloSpec& spec);

/// One CSV cell for a JSON value: numbers to 17 significant digits, null as empty, strings as they are (the names in
/// records are emff's own: outcome names, DOF names, keys).
std::string csv_cell(const nlohmann::json& value);

/// CVODE's counters of one run (steps, evaluations, failures, step sizes, last order), for every run's summary.
nlohmann::json integrator_statistics_to_json(const sim::IntegratorStatistics& statistics);

}  // namespace emff::io
