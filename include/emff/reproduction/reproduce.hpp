#pragma once
/// The whole paper in one call (the `emff reproduce` job): each section a step (steps.hpp), written into a staging
/// folder (report_data.hpp), rendered (renderer.hpp) and swapped in as a whole (io::ReportFolder). A step that fails
/// is marked in summary.json and in the report with its cause, cost level and offset; the rest stays complete.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "emff/io/pair_scenario.hpp"
#include "emff/reproduction/renderer.hpp"

namespace emff::reproduction {

struct ReproductionOptions {
  std::filesystem::path out = "out/paper";   ///< replaced as a whole, and only if emff made it (io::ReportFolder)
  std::optional<double> horizon_s;           ///< override of [simulation] horizon_s (e.g. short runs in CI)
  std::optional<long> max_steps_per_output;  ///< override of [simulation] max_steps_per_output
  std::optional<double> max_wall_time_s;     ///< override of [simulation] max_wall_time_s (per run)
  double boundary_precision_percent = 0.5;
  long roa_points_r = 9, roa_points_attitude = 5;    ///< the region-of-attraction grid (--roa-grid)
  int threads = 0;                                   ///< threads of the region of attraction (0: all cores)
  std::optional<Renderer> renderer;                  ///< unset: data and summary.json only (--no-render)
  bool quiet = false;                                ///< no progress messages
  std::function<void(const std::string&)> progress;  ///< called at the start of each step (stderr in the CLI)
};

struct ReproductionResult {
  std::filesystem::path out;
  int comparisons = 0;                                                     ///< every row
  int independent = 0, independent_passed = 0, independent_differing = 0;  ///< the rows that prove something
  int not_computed = 0;
  int failures = 0;  ///< failed parts of steps; > 0 means the report is partial
  double wall_time_s = 0.0;
};

/// Throws std::invalid_argument for a --out that emff may not replace, io::OutputError for the environment (a folder
/// that cannot be written, a renderer that fails), sim::Cancelled when interrupted; in every case the previous
/// report stays as it was and no staging folder is left.
ReproductionResult reproduce_paper(const io::PairScenario& scenario, const ReproductionOptions& options);

}  // namespace emff::reproduction
