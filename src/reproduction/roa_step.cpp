// The report's region of attraction: for each design, the verdict of the nonlinear closed loop over a grid of initial
// Δr and Δα1, on all cores (each point is independent, so the map is the same for any thread count).
#include <fmt/format.h>

#include <mutex>
#include <numeric>

#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/run_output.hpp"
#include "emff/reproduction/steps.hpp"
#include "emff/sim/cancellation.hpp"

namespace emff::reproduction {

RoaStep roa_step(const Context& context, const linear::Linearization& linearization,
                 const std::map<std::string, control::SteadySpinLqr>& designs) {
  RoaStep step;
  const double r0 = context.scenario.parameters.radius_m;
  // Two thirds of the divergence bound on Δr (±60 % of r0 with the paper's 0.9) and 0.3 of it on the angle (±0.3 rad).
  const double r_edge = 2.0 / 3.0 * context.base.bounds.separation_fraction * r0;
  const double angle_edge = 0.3 * context.base.bounds.angle_rad;
  ensemble::GridAxis r{"r", -r_edge, r_edge, context.roa_points_r, false};
  ensemble::GridAxis attitude{kRoaAttitudeDof, -angle_edge, angle_edge, context.roa_points_attitude, false};
  if (r.points < 2 || attitude.points < 2 || r.points * attitude.points > 100'000) {
    throw std::invalid_argument(
        fmt::format("the region-of-attraction grid {} × {} must have 2 to 100000 points, at "
                    "least 2 per axis",
                    r.points, attitude.points));
  }
  const std::vector<double> rs = r.values(), as = attitude.values();
  const int attitude_index = *sim::initial_deviation_index(kRoaAttitudeDof);
  std::vector<long> indices(static_cast<std::size_t>(r.points * attitude.points));
  std::iota(indices.begin(), indices.end(), 0L);
  for (const auto& [level, design] : designs) {
    try {
      const auto plant = pair_plant(context, context.model, linearization, design.lqr.K);
      RoaMap map{level, r, attitude, std::vector<nlohmann::json>(indices.size()), r0};
      ensemble::parallel_for(indices, context.threads, [&](long index) {
        sim::RunOptions o = context.base;
        o.linear = false;
        sim::InitialDeviation initial;
        initial.values(model::kR) = rs[static_cast<std::size_t>(index % r.points)];
        initial.values(attitude_index) = as[static_cast<std::size_t>(index / r.points)];
        o.start = initial.values;
        nlohmann::json record = io::run_record(sim::summarize(sim::run_closed_loop(*plant, o)));
        record["index"] = index;
        record["r"] = initial.values(model::kR);
        record[kRoaAttitudeDof] = initial.values(attitude_index);
        map.points[static_cast<std::size_t>(index)] = std::move(record);
      });
      step.maps.push_back(std::move(map));
    } catch (const sim::Cancelled&) {
      throw;
    } catch (const std::exception& e) {
      step.failures.push_back({"region of attraction", level, std::nullopt, "", e.what()});
    }
  }
  return step;
}

}  // namespace emff::reproduction
