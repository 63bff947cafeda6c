#include "scenario_keys.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <set>

namespace emff::io::detail {
namespace {

constexpr std::size_t kMaxOffsets = 16;        // emff reproduce runs levels × offsets × 2 starts
constexpr double kMaxMonteCarloSamples = 1e7;  // a day of 10 h runs on a thousand cores; the journal's size
constexpr std::size_t kMaxDispersions = 64;

}  // namespace

void read_run_keys(TableReader& t, const SharedKeyRules& rules, ScenarioCommon& out) {
  sim::RunOptions& o = out.simulation;
  if (auto v = t.optional_number("horizon_s", in_range(1e-3, 1e8))) o.horizon_s = *v;
  if (auto v = t.optional_number("output_interval_s", in_range(1e-3, 1e8))) o.output_interval_s = *v;
  if (auto v = t.optional_number("initial_output_interval_s", in_range(0.0, 1e8))) o.initial_output_interval_s = *v;
  if (auto v = t.optional_number("initial_output_until_s", in_range(0.0, 1e8))) o.initial_output_until_s = *v;
  if (auto v = t.optional_number("relative_tolerance", in_range(1e-14, 1e-2))) o.integrator.relative_tolerance = *v;
  if (auto v = t.optional_number("max_steps_per_output", whole_number(1, 1e9))) {
    o.integrator.max_steps = static_cast<long>(*v);
  }
  if (auto v = t.optional_number("max_wall_time_s", in_range(0.0, 1e6))) o.integrator.max_wall_time_s = *v;
  sim::ActuatorLimits& limits = out.limits;
  if (auto v = t.optional_number("dipole_limit_Am2", in_range(1e-3, 1e12))) {
    limits.dipole_Am2 = *v;
    limits.dipole_limit_origin = "[simulation] dipole_limit_Am2";
  }
  if (auto v = t.optional_number("torque_limit_Nm", in_range(1e-9, 1e6))) limits.torque_Nm = *v;
  if (auto v = t.optional_number("wheel_speed_limit_rpm", in_range(1.0, 1e6))) {
    limits.wheel_speed_rad_s = *v * 2.0 * std::numbers::pi / 60.0;
  }
  // Collision: two craft closer than (1 − this) of their nominal distance (the pair: Δr ≤ −this · r0; its older
  // name). Escape: farther apart than (1 + divergence_escape_fraction) of it.
  if (t.has("divergence_separation_fraction") && t.has("divergence_radius_fraction")) {
    throw t.error("divergence_radius_fraction",
                  "give divergence_separation_fraction or its older name divergence_radius_fraction, not both",
                  "one of the two keys");
  }
  const NumberRule collision{"in [0.001, 0.999] (at 1 the craft would touch centre to centre)",
                             [](double v) { return std::isfinite(v) && v >= 1e-3 && v <= 0.999; }};
  for (const char* key : {"divergence_separation_fraction", "divergence_radius_fraction"}) {
    if (auto v = t.optional_number(key, collision)) o.bounds.separation_fraction = *v;
  }
  if (auto v = t.optional_number("divergence_escape_fraction", in_range(1e-3, 100.0))) o.bounds.escape_fraction = *v;
  const NumberRule angle{fmt::format("in [0.001, {:g}] ({})", rules.max_angle_rad, rules.angle_reason),
                         [max = rules.max_angle_rad](double v) { return std::isfinite(v) && v >= 1e-3 && v <= max; }};
  if (auto v = t.optional_number("divergence_angle_rad", angle)) o.bounds.angle_rad = *v;
  if (auto v = t.optional_number("divergence_rate_per_s", in_range(1e-9, 1e4))) o.bounds.rate_per_s = *v;
  if (auto deviation_limits = t.table("limits")) {
    sim::DeviationLimits& l = o.limits;
    if (auto v = deviation_limits->optional_number("separation_fraction", in_range(1e-3, 100.0)))
      l.separation_fraction = *v;
    if (auto v = deviation_limits->optional_number("angle_rad", angle)) l.angle_rad = *v;
    if (auto v = deviation_limits->optional_number("rate_per_s", in_range(1e-9, 1e4))) l.rate_per_s = *v;
    const std::set<std::string> criteria =
        deviation_limits->string_set("fail_when_exceeded", {"separation_fraction", "angle_rad", "rate_per_s"});
    l.fail_on_separation = criteria.count("separation_fraction") > 0;
    l.fail_on_angle = criteria.count("angle_rad") > 0;
    l.fail_on_rate = criteria.count("rate_per_s") > 0;
    deviation_limits->reject_unknown_keys();
  }
  if (auto v = t.optional_number("convergence_fraction", in_range(1e-12, 1.0))) o.convergence_fraction = *v;
  if (auto v = t.optional_number("perturbation_size", in_range(0.0, sim::kMaxPerturbationSize))) {
    o.perturbation.size = *v;
  }
  if (auto v = t.optional_number("perturbation_seed", whole_number(0, 9007199254740992.0))) {
    o.perturbation.seed = static_cast<std::uint64_t>(*v);
  }
  const std::string method = t.string("method", {"bdf", "adams"}, "bdf");
  o.integrator.method = method == "bdf" ? sim::Method::kBdf : sim::Method::kAdams;
  const std::string jacobian = t.string("jacobian", {"exact", "difference-quotient"}, "exact");
  o.integrator.jacobian = jacobian == "exact" ? sim::JacobianSource::kExact : sim::JacobianSource::kDifferenceQuotient;
  if (t.has("offsets_percent")) {
    const std::pair<double, double> range = rules.offset_range_percent(out);
    const double low = range.first, high = range.second;  // named, not bound: a lambda captures them below
    const NumberRule inside{fmt::format("finite, {:g} < value < {:g} ({})", low, high, rules.offset_reason),
                            [low, high](double v) { return std::isfinite(v) && v > low && v < high; }};
    out.offsets_percent = t.number_list("offsets_percent", 1, kMaxOffsets, inside);
    // Each offset names the report's files and figures with 6 significant digits: two that print alike would
    // overwrite each other's runs.
    std::set<std::string> printed;
    for (double offset : out.offsets_percent) {
      if (!printed.insert(fmt::format("{:g}", offset)).second) {
        throw t.error("offsets_percent", fmt::format("{:g} is given twice (to 6 significant digits)", offset),
                      "distinct offsets (they name the report's files)");
      }
    }
  }
}

namespace {

std::array<std::optional<double>, 3> read_axis_limits(TableReader& t, const std::string& key, const NumberRule& rule,
                                                      bool per_axis, double to_si = 1.0) {
  std::array<std::optional<double>, 3> out;
  if (!t.has(key)) return out;
  if (per_axis && t.is_array(key)) {
    const auto v = t.triple(key, rule);
    for (std::size_t a = 0; a < 3; ++a) out[a] = v[a] * to_si;
  } else {
    out.fill(t.number(key, rule) * to_si);
  }
  return out;
}

}  // namespace

sim::CraftActuatorLimits read_craft_limits(TableReader& t, bool speed_per_axis) {
  sim::CraftActuatorLimits limits;
  limits.dipole_Am2 = read_axis_limits(t, "dipole_limit_Am2", in_range(1e-3, 1e12), true);
  limits.torque_Nm = read_axis_limits(t, "torque_limit_Nm", in_range(1e-9, 1e6), true);
  limits.wheel_speed_rad_s =
      read_axis_limits(t, "wheel_speed_limit_rpm", in_range(1.0, 1e6), speed_per_axis, 2.0 * std::numbers::pi / 60.0);
  // The coils as built: a calibration error of the dipole per ampere, and a small rotation of the triad.
  limits.coil_gain = t.optional_number("coil_gain", in_range(0.5, 1.5)).value_or(1.0);
  if (t.has("coil_misalignment_rad")) {
    limits.coil_misalignment_rad = t.triple("coil_misalignment_rad", in_range(-0.2, 0.2));
  }
  // Where the coils' centre is, from the craft's centre of mass (a mass property of the craft as built).
  if (t.has("coil_offset_m")) limits.coil_offset_m = t.triple("coil_offset_m", in_range(-2.0, 2.0));
  return limits;
}

void read_coils(TableReader& t, const SharedKeyRules& rules, ScenarioCommon& out) {
  sizing::CoilDesign d;
  const double largest = rules.max_coil_radius_m;
  d.radius_m = t.number("radius_m", {fmt::format("0.01 <= value < {:g} ({})", largest, rules.coil_radius_reason),
                                     [largest](double v) { return std::isfinite(v) && v >= 0.01 && v < largest; }});
  d.turns = t.optional_number("turns", whole_number(1, 1e7));
  d.max_current_A = t.optional_number("max_current_A", in_range(1e-3, 1e6));
  d.mass_kg = t.optional_number("mass_kg", in_range(1e-3, 1e4));
  d.wire_technology_A_m_per_kg = t.optional_number("wire_technology_A_m_per_kg", in_range(1.0, 1e9));
  const std::string model = t.string("force_model", {"far_field", "near_field"}, "far_field");
  model::CoilGeometry geometry;
  geometry.radius_m = d.radius_m;
  if (auto v = t.optional_number("quadrature_nodes", whole_number(2, 512))) {
    geometry.quadrature_nodes = static_cast<int>(*v);
  }
  geometry.rule = t.string("quadrature", {"gauss-legendre", "trapezoid"}, "gauss-legendre") == "trapezoid"
                      ? model::CoilQuadratureRule::kTrapezoid
                      : model::CoilQuadratureRule::kGaussLegendre;
  out.force_model = model == "near_field" ? model::ForceModel::kNearField : model::ForceModel::kFarField;
  if (out.force_model == model::ForceModel::kNearField) out.near_field_coils = geometry;
  std::optional<sizing::DipoleCapability> capability;
  try {
    capability = sizing::dipole_capability(d);
  } catch (const std::invalid_argument& e) {
    const char* key = !d.turns && d.max_current_A                              ? "max_current_A"
                      : d.turns && !d.max_current_A && !d.mass_kg              ? "turns"
                      : d.mass_kg && !d.wire_technology_A_m_per_kg && !d.turns ? "mass_kg"
                                                                               : "wire_technology_A_m_per_kg";
    throw t.error(key, e.what(),
                  "turns with max_current_A (Eq. 19), or mass_kg with wire_technology_A_m_per_kg (Eq. 82)");
  }
  if (capability) {
    sim::ActuatorLimits& limits = out.limits;
    if (limits.dipole_Am2) {
      throw t.error(d.turns ? "turns" : "mass_kg",
                    "the coil design gives a dipole limit, and [simulation] dipole_limit_Am2 gives another",
                    "one of the two");
    }
    limits.dipole_Am2 = capability->max_dipole_Am2;
    limits.dipole_limit_origin = "[coils] " + capability->formula;
  }
  out.coil_design = d;
  t.reject_unknown_keys();
}

void read_montecarlo(TableReader& t, const toml::table& document, MonteCarloSpec& spec) {
  if (auto v = t.optional_number("samples", whole_number(1, kMaxMonteCarloSamples))) {
    spec.samples = static_cast<long>(*v);
  }
  if (auto v = t.optional_number("seed", whole_number(0, 9007199254740992.0))) {
    spec.seed = static_cast<std::uint64_t>(*v);
  }
  if (t.string("gain", {"nominal", "redesigned"}, "nominal") == "redesigned") spec.gain = SampleGain::kRedesigned;
  if (t.string("sampling", {"random", "latin_hypercube"}, "random") == "latin_hypercube") {
    spec.sampling = Sampling::kLatinHypercube;
  }
  if (auto dispersions = t.table("dispersions")) {
    const std::vector<std::string> keys = dispersions->all_keys();
    if (keys.size() > kMaxDispersions) {
      throw t.error("dispersions", fmt::format("{} dispersions", keys.size()),
                    fmt::format("at most {}", kMaxDispersions));
    }
    for (const std::string& key : keys) {
      auto d = dispersions->table(key);
      if (!d) throw dispersions->error(key, "expected an inline table { distribution = ..., ... }", "a table");
      try {
        (void)parse_override_path(key, dispersions->dotted("\"" + key + "\""));
      } catch (const ScenarioError&) {
        throw dispersions->error(key, "not a scenario key path", "a key as for --set, e.g. simulation.initial.r");
      }
      if (key.rfind("montecarlo", 0) == 0) {
        throw dispersions->error(key, "a dispersion cannot set the [montecarlo] table itself", "a scenario key");
      }
      Dispersion dispersion;
      dispersion.key = key;
      const std::string kind = d->string("distribution", {"normal", "uniform"}, "");
      if (kind.empty()) throw d->error("distribution", "required key is missing", "\"normal\" or \"uniform\"");
      const NumberRule finite{"finite", [](double v) { return std::isfinite(v); }};
      if (kind == "normal") {
        dispersion.distribution = Distribution::kNormal;
        dispersion.sigma = d->number("sigma", in_range(0.0, 1e12));
        dispersion.truncate_sigma = d->optional_number("truncate_sigma", in_range(0.5, 10.0)).value_or(3.0);
        const std::optional<double> nominal = key.rfind("simulation.initial.", 0) == 0
                                                  ? number_at(document, key).value_or(0.0)
                                                  : number_at(document, key);
        const std::optional<double> mean = d->optional_number("mean", finite);
        if (!mean && !nominal) {
          throw d->error("mean", fmt::format("{} has no number in the scenario to disperse about", key),
                         "give mean, or set the key in the scenario");
        }
        dispersion.mean = mean ? *mean : *nominal;
      } else {
        dispersion.distribution = Distribution::kUniform;
        dispersion.low = d->number("low", finite);
        dispersion.high = d->number("high", finite);
        if (!(dispersion.high >= dispersion.low)) {
          throw d->error("high", fmt::format("high {:g} is below low {:g}", dispersion.high, dispersion.low),
                         "high >= low");
        }
      }
      d->reject_unknown_keys();
      spec.dispersions.push_back(dispersion);
    }
  }
  t.reject_unknown_keys();
}

}  // namespace emff::io::detail
