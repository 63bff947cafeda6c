#pragma once
/// The report of a closed-loop formation (`emff reproduce --scenario <formation>`; docs/n-craft-control.md §7): the
/// trim, every cost level's design with its spectrum and mode accounting, the closed loop from the scenario's start
/// at every level beside the linear loop, and the stability boundary along the expansion at the default level,
/// written into a report folder that replaces the previous one as a whole (io::ReportFolder), with figures and
/// report.md/.html from python/emff_report/formation_report.py.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "emff/io/formation_scenario.hpp"
#include "emff/reproduction/renderer.hpp"

namespace emff::reproduction {

struct FormationReportOptions {
  std::filesystem::path out;                 ///< replaced as a whole, and only if emff made it
  std::optional<double> horizon_s;           ///< override of the scenario's horizon_s
  std::optional<long> max_steps_per_output;  ///< override of max_steps_per_output
  std::optional<double> max_wall_time_s;     ///< per run
  double boundary_precision_percent = 0.5;
  double boundary_step_percent = 2.5;
  int threads = 0;                   ///< of the boundary scan's trials (0: all cores)
  std::optional<Renderer> renderer;  ///< unset: data and summary.json only
  bool quiet = false;
  std::function<void(const std::string&)> progress;
};

struct FormationReportResult {
  std::filesystem::path out;
  int levels = 0;     ///< cost levels designed
  int converged = 0;  ///< of their runs from the scenario's start
  std::optional<double> critical_expansion_percent;
  int failures = 0;  ///< parts that could not be computed (a level whose design failed); > 0: partial report
  double wall_time_s = 0.0;
};

/// Throws model::FormationTrimError when the array cannot be held (nothing to report), std::invalid_argument for a
/// scenario without a [spin] table or a --out emff may not replace, io::OutputError for the environment,
/// sim::Cancelled when interrupted; in every case the previous report stays as it was.
FormationReportResult reproduce_formation(const io::FormationScenario& scenario, const FormationReportOptions& options);

}  // namespace emff::reproduction
