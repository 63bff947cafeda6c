#pragma once
/// The report folder's data, written from the steps' results: each step's CSV and JSON files under data/, and its
/// part of summary.json (whose contract is python/emff_report/summary.schema.json). Every file is written atomically.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "emff/reproduction/steps.hpp"

namespace emff::reproduction {

/// data/open_loop_eigenvalues.csv; returns {trim, open_loop, controllability}.
nlohmann::json write_spectrum(const std::filesystem::path& folder, const SpectrumStep& step);
/// data/closed_loop_eigenvalues.csv; returns designs (each `emff design --json` without P).
nlohmann::json write_designs(const std::filesystem::path& folder, const DesignsStep& step);
/// data/simulation_<level>_<offset>pct[_attitude].csv; returns runs[] (each `emff simulate --json` plus csv, start).
nlohmann::json write_runs(const std::filesystem::path& folder, const RunsStep& step, const io::PairScenario& scenario);
/// data/saturation_<level>_<offset>pct.csv; returns saturation: the hardware, and for every limited run its verdict,
/// cause and record beside the ideal-actuator run from the same start (`ideal`, when that run exists): each limited
/// actuator's limit, the ideal run's peak demand of it and the limited run's time at the limit.
nlohmann::json write_saturation(const std::filesystem::path& folder, const SaturationStep& step, const RunsStep* ideal,
                                const io::PairScenario& scenario);
/// data/stiffening_<momentum>_<loop>.csv; returns stiffening.
nlohmann::json write_stiffening(const std::filesystem::path& folder, const StiffeningStep& step);
/// Returns n_craft (no files).
nlohmann::json n_craft_json(const NCraftStep& step);
/// data/boundary_<level>.csv; returns boundary (per level, `emff boundary --json`).
nlohmann::json write_boundary(const std::filesystem::path& folder, const BoundaryStep& step,
                              const io::PairScenario& scenario, const sim::RunOptions& options);
/// data/coil_force_vs_separation.csv and data/coil_worked_example.json; returns sizing.
nlohmann::json write_sizing(const std::filesystem::path& folder, const SizingStep& step);

nlohmann::json failure_json(const StepFailure& failure);

/// The pair's 20 start coordinates by name (sim::initial_deviation_names).
nlohmann::json initial_deviation_json(const sim::InitialDeviation& deviation);

/// The figures the renderer draws, each {name, section, kind, caption, ...}: Figs. 4, 5, 12, the response figures of
/// the runs that exist (6-11 for the paper's level, radial; 6t-11t with the attitude error), the boundary scan and
/// the stiffening comparison (when their steps ran).
/// data/roa_<level>.csv per map, and summary.json's "roa": per level the axes, the counts and the CSV.
nlohmann::json write_roa(const std::filesystem::path& folder, const RoaStep& step);

/// data/montecarlo_<level>.json (the montecarlo summary, as `emff montecarlo` writes it) and summary.json's
/// "robustness": the level, the file, the sample count, the converged fraction with its interval, the counts per
/// outcome and the dispersions in sensitivity order; null when the scenario declares no dispersions.
nlohmann::json write_robustness(const std::filesystem::path& folder, const RobustnessStep& step);

nlohmann::json figure_specs(const RunsStep* runs, const std::string& paper_level, bool spectrum, bool boundary,
                            bool roa, bool stiffening, bool designs, bool sizing, bool robustness = false);

}  // namespace emff::reproduction
