#include "emff/ensemble/grid_axis.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace emff::ensemble {
namespace {

std::optional<double> finite_number(std::string_view text) {
  if (text.size() > 1 && text.front() == '+' && text[1] != '-') text.remove_prefix(1);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value))
    return std::nullopt;
  return value;
}

}  // namespace

std::vector<double> GridAxis::values() const {
  std::vector<double> v(static_cast<std::size_t>(points));
  for (long k = 0; k < points; ++k) {
    const double s = points == 1 ? 0.0 : static_cast<double>(k) / static_cast<double>(points - 1);
    v[static_cast<std::size_t>(k)] = geometric ? low * std::pow(high / low, s) : low + (high - low) * s;
  }
  if (points > 1) v.back() = high;
  return v;
}

GridAxis parse_grid_axis(std::string_view spec, const std::string& option, bool geometric) {
  const std::string usage = fmt::format("{} {}: expected NAME:LO:HI:N (N values from LO to HI, both included)", option,
                                        std::string(spec.substr(0, 200)));
  std::size_t cut[3];
  std::size_t end = spec.size();
  for (int i = 2; i >= 0; --i) {
    const auto colon = spec.rfind(':', end == 0 ? 0 : end - 1);
    if (colon == std::string_view::npos || end == 0) throw std::invalid_argument(usage);
    cut[i] = colon;
    end = colon;
  }
  GridAxis axis;
  axis.name = std::string(spec.substr(0, cut[0]));
  axis.geometric = geometric;
  const auto low = finite_number(spec.substr(cut[0] + 1, cut[1] - cut[0] - 1));
  const auto high = finite_number(spec.substr(cut[1] + 1, cut[2] - cut[1] - 1));
  const std::string_view n_text = spec.substr(cut[2] + 1);
  long n = 0;
  const auto [ptr, ec] = std::from_chars(n_text.data(), n_text.data() + n_text.size(), n);
  if (axis.name.empty() || !low || !high || ec != std::errc() || ptr != n_text.data() + n_text.size()) {
    throw std::invalid_argument(usage);
  }
  if (n < 1 || n > kMaxAxisPoints) {
    throw std::invalid_argument(fmt::format("{}: N = {} is outside [1, {}]", usage, n, kMaxAxisPoints));
  }
  if (*low > *high) throw std::invalid_argument(fmt::format("{}: LO {:g} is above HI {:g}", usage, *low, *high));
  if (n == 1 && *low != *high) throw std::invalid_argument(fmt::format("{}: one point needs LO = HI", usage));
  if (n > 1 && *low == *high) throw std::invalid_argument(fmt::format("{}: {} points need LO < HI", usage, n));
  if (geometric && !(*low * *high > 0.0)) {
    throw std::invalid_argument(
        fmt::format("{}: a geometric (--log) axis needs LO and HI of one sign, not zero", usage));
  }
  axis.low = *low;
  axis.high = *high;
  axis.points = n;
  return axis;
}

}  // namespace emff::ensemble
