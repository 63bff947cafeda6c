#pragma once
/// The critical offset (the boundary scan along the expansion) against one scenario parameter, KEY:LO:HI:N with KEY a
/// dotted key as for --set (several keys joined by commas take the same value): each value is the scenario with
/// that override, designed anew and scanned, and summarised as a record. Either kind of scenario; shared by
/// `emff sweep` and the Python module (docs/ensembles.md).
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/grid_axis.hpp"
#include "emff/io/scenario.hpp"
#include "emff/sim/boundary_scan.hpp"

namespace emff::ensemble {

struct SweepSpec {
  GridAxis axis;                  ///< its name is the keys as given, comma-separated
  std::vector<std::string> keys;  ///< each a scenario key path
};

/// Parses KEY[,KEY...]:LO:HI:N (geometric spacing with `geometric`). Throws std::invalid_argument naming `option` for
/// a malformed axis, a key that is not a key path, a key given twice, or a key of the start or of [montecarlo] (map
/// starts with a region-of-attraction map instead).
SweepSpec parse_sweep(const std::string& spec, const std::string& option, bool geometric);

/// The overrides that set every key to `value`.
std::vector<io::Override> sweep_overrides(const SweepSpec& sweep, double value, const std::string& origin);

/// Reparses the scenario at every value, so that no value refused half-way stops a sweep (ScenarioError naming it).
void check_sweep_values(const io::Scenario& scenario, const SweepSpec& sweep);

/// What a sweep's runs share: the cost level, the command line's adjustments of each value's [simulation] settings,
/// the scan's range and precision, and the fixed part of its starts by name (its expansion is the scan's).
struct SweepRun {
  std::string level;
  std::function<void(sim::RunOptions&)> adjust;
  sim::BoundaryScanOptions scan;  ///< its start is set per value from `base`
  sim::NamedValues base;
};

/// What names a sweep in its journal and outputs: kind, the scenario's hash, the cost, the parameter axis, the scan and
/// the nominal's run settings.
nlohmann::json sweep_header(const ClosedLoopCase& nominal, const SweepSpec& sweep, const SweepRun& run);

/// Value `index`: the scenario with its overrides, designed and scanned. A design that fails is a record of its own
/// ({design: "failed", message}); otherwise design "ok" and the scan's critical offset, its failure, the flags, the
/// transitions, the trial and unresolved counts, the predicted first unstable offset and the design's slowest
/// closed-loop eigenvalue.
nlohmann::json sweep_record(const io::Scenario& scenario, const SweepSpec& sweep, const SweepRun& run, long index);

/// The summary: header (without the emff version), the scenario, and the records by index as "values".
nlohmann::json sweep_summary(const io::Scenario& scenario, nlohmann::json header,
                             const std::vector<nlohmann::json>& records);

/// One row per value.
std::string sweep_csv(const SweepSpec& sweep, const std::vector<nlohmann::json>& records);

}  // namespace emff::ensemble
