#include "emff/sim/closed_loop_plant.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace emff::sim {

std::string unstable_dofs(const EquilibriumStability& e) {
  std::vector<std::string> names;
  for (const auto& mode : e.unstable_modes) {
    for (const auto& p : mode.dominant) {
      if (std::find(names.begin(), names.end(), p.dof) == names.end()) names.push_back(p.dof);
    }
  }
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : " ") + n;
  return out;
}

void ClosedLoopPlant::demand_of_deviation(Eigen::Ref<const Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> u) const {
  u = nominal_input();
  u.noalias() -= deviation_gain() * z;
}

void ClosedLoopPlant::clamp_at_limits(Eigen::Ref<Eigen::VectorXd> u) const {
  const std::vector<InputChannel>& channels = input_channels();
  for (std::size_t i = 0; i < channels.size(); ++i) {
    if (!channels[i].limit) continue;
    double& value = u(static_cast<Eigen::Index>(i));
    value = std::clamp(value, -*channels[i].limit, *channels[i].limit);
  }
}

void ClosedLoopPlant::input(double time_s, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const {
  demand(time_s, x, u);
  clamp_at_limits(u);
}

void ClosedLoopPlant::demand(double time_s, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const {
  Eigen::VectorXd z(deviation_size());
  deviation(time_s, x, z);
  demand_of_deviation(z, u);
}

Eigen::VectorXd bound_view_of(const ClosedLoopPlant& plant, const Eigen::VectorXd& z) {
  Eigen::VectorXd view(plant.bound_view_size());
  plant.bound_view(z, view);
  return view;
}

const char* to_string(BoundKind kind) {
  switch (kind) {
    case BoundKind::kSeparation:
      return "separation";
    case BoundKind::kAttitude:
      return "attitude";
    case BoundKind::kRate:
      return "rate";
  }
  return "unknown";
}

double bound_norm(const DivergenceBound& bound, Eigen::Ref<const Eigen::VectorXd> view) {
  double squared = 0.0;
  for (std::size_t k = 0; k < bound.entries.size(); ++k) {
    double w = view(bound.entries[k]);
    if (!bound.subtracted.empty()) w -= view(bound.subtracted[k]);
    if (!bound.offset.empty()) w += bound.offset[k];
    squared += w * w;
  }
  return std::sqrt(squared);
}

namespace {

/// w of a bound at a bound view, with or without its constant offset (a direction has none).
Eigen::VectorXd components(const DivergenceBound& bound, const Eigen::VectorXd& view, bool with_offset) {
  Eigen::VectorXd w(static_cast<Eigen::Index>(bound.entries.size()));
  for (std::size_t k = 0; k < bound.entries.size(); ++k) {
    double v = view(bound.entries[k]);
    if (!bound.subtracted.empty()) v -= view(bound.subtracted[k]);
    if (with_offset && !bound.offset.empty()) v += bound.offset[k];
    w(static_cast<Eigen::Index>(k)) = v;
  }
  return w;
}

/// The smallest s > 0 at which |a + s d| leaves (lower, limit), for a inside; infinite if it never does. The roots of
/// |d|² s² + 2 a·d s + |a|² − bound² in the forms without cancellation.
double first_exit(const Eigen::VectorXd& a, const Eigen::VectorXd& d, std::optional<double> lower, double limit) {
  const double dd = d.squaredNorm();
  if (!(dd > 0.0)) return std::numeric_limits<double>::infinity();
  const double ad = a.dot(d);
  const double c = a.squaredNorm() - limit * limit;  // < 0 inside
  const double discriminant = ad * ad - dd * c;
  double s = ad > 0.0 ? -c / (ad + std::sqrt(discriminant)) : (std::sqrt(discriminant) - ad) / dd;
  if (lower && ad < 0.0) {  // moving toward w = 0: it may pass inside the lower bound first
    const double c_lower = a.squaredNorm() - *lower * *lower;  // > 0 inside
    const double disc_lower = ad * ad - dd * c_lower;
    if (disc_lower >= 0.0) s = std::min(s, c_lower / (std::sqrt(disc_lower) - ad));
  }
  return s;
}

bool inside(const DivergenceBound& b, double norm) { return norm < b.limit && (!b.lower || norm > *b.lower); }

}  // namespace

BoundReach bound_reach(const ClosedLoopPlant& plant, const std::vector<DivergenceBound>& bounds,
                       const Eigen::VectorXd& base, const Eigen::VectorXd& direction) {
  // The start deviation and the bound view are linear in the start, so the view of base + s·direction is
  // view(base) + s·view(direction).
  const Eigen::VectorXd view_base =
      base.size() ? bound_view_of(plant, plant.start_deviation(base)) : Eigen::VectorXd::Zero(plant.bound_view_size());
  const Eigen::VectorXd view_direction = bound_view_of(plant, plant.start_deviation(direction));
  BoundReach reach{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), {}, {}};
  for (const DivergenceBound& b : bounds) {
    const Eigen::VectorXd at = components(b, view_base, true), along = components(b, view_direction, false);
    if (!inside(b, at.norm())) {
      reach.positive = reach.negative = 0.0;
      reach.positive_bound = reach.negative_bound = b.name;
      return reach;
    }
    double up = std::numeric_limits<double>::infinity(), down = up;
    if (at.isZero(0.0) && !b.lower) {
      // From the nominal the reach is the bound over the direction's size, both ways (no root to round).
      if (along.norm() > 0.0) up = down = b.limit / along.norm();
    } else {
      up = first_exit(at, along, b.lower, b.limit);
      down = first_exit(at, Eigen::VectorXd(-along), b.lower, b.limit);
    }
    if (up < reach.positive) reach = {up, reach.negative, b.name, reach.negative_bound};
    if (down < reach.negative) reach = {reach.positive, down, reach.positive_bound, b.name};
  }
  return reach;
}

void require_inside_bounds(const ClosedLoopPlant& plant, const std::vector<DivergenceBound>& bounds,
                           const Eigen::VectorXd& start) {
  const Eigen::VectorXd view = bound_view_of(plant, plant.start_deviation(start));
  for (const DivergenceBound& b : bounds) {
    const double size = bound_norm(b, view);
    if (inside(b, size)) continue;
    const char* space = b.unit.empty() ? "" : " ";
    if (b.lower && !(size > *b.lower)) {
      throw std::invalid_argument(fmt::format(
          "the start's {} = {:g}{}{} is at or inside its collision bound {:g}{}{}; start outside it or narrow it",
          b.name, size, space, b.unit, *b.lower, space, b.unit));
    }
    throw std::invalid_argument(fmt::format(
        "the start's {} = {:g}{}{} is at or beyond its bound {}{:g}{}{}; start inside the bound or widen it", b.name,
        size, space, b.unit, b.offset.empty() ? "±" : "", b.limit, space, b.unit));
  }
}

int start_axis_index(const ClosedLoopPlant& plant, const std::string& name) {
  const auto& axes = plant.start_axes();
  for (std::size_t i = 0; i < axes.size(); ++i) {
    if (axes[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<int> start_axis_indices(const ClosedLoopPlant& plant, const NamedValues& values) {
  const auto& axes = plant.start_axes();
  std::vector<int> indices;
  for (const auto& [name, value] : values) {
    const int axis = start_axis_index(plant, name);
    if (axis < 0) {
      throw std::invalid_argument(
          fmt::format("unknown name \"{}\" of a start coordinate; use {}", name, plant.start_axis_summary()));
    }
    if (std::find(indices.begin(), indices.end(), axis) != indices.end()) {
      throw std::invalid_argument(fmt::format("the start gives {} twice", name));
    }
    if (!std::isfinite(value)) throw std::invalid_argument(fmt::format("the start's {} is not finite", name));
    indices.push_back(axis);
  }
  // An axis that replaces others (the expansion replaces every position offset) beside one of them is ambiguous.
  auto given = [&](int axis) {
    for (std::size_t k = 0; k < indices.size(); ++k) {
      if (indices[k] == axis && values[k].second != 0.0) return true;
    }
    return false;
  };
  for (std::size_t a = 0; a < axes.size(); ++a) {
    if (axes[a].replaces.empty() || !given(static_cast<int>(a))) continue;
    for (const int r : axes[a].replaces) {
      if (given(r)) {
        const std::string& other = axes[static_cast<std::size_t>(r)].name;
        throw std::invalid_argument(
            fmt::format("the start gives {} and {}, which both set {}; give one", axes[a].name, other, other));
      }
    }
  }
  return indices;
}

}  // namespace emff::sim
