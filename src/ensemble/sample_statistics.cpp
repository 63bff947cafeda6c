#include "emff/ensemble/sample_statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace emff::ensemble {
namespace {

std::vector<double> finite_sorted(const std::vector<double>& values) {
  std::vector<double> out;
  for (double v : values) {
    if (std::isfinite(v)) out.push_back(v);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

double quantile_of_sorted(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double h = (static_cast<double>(sorted.size()) - 1.0) * std::clamp(q, 0.0, 1.0);
  const auto below = static_cast<std::size_t>(std::floor(h));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  return sorted[below] + (h - static_cast<double>(below)) * (sorted[above] - sorted[below]);
}

SampleStatistics sample_statistics(const std::vector<double>& values) {
  const std::vector<double> v = finite_sorted(values);
  SampleStatistics s;
  s.count = static_cast<long>(v.size());
  if (v.empty()) return s;
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  if (v.size() > 1) {
    double squares = 0.0;
    for (double x : v) squares += (x - s.mean) * (x - s.mean);
    s.standard_deviation = std::sqrt(squares / static_cast<double>(v.size() - 1));
  }
  s.q05 = quantile_of_sorted(v, 0.05);
  s.q50 = quantile_of_sorted(v, 0.50);
  s.q95 = quantile_of_sorted(v, 0.95);
  s.min = v.front();
  s.max = v.back();
  return s;
}

std::vector<double> data_bin_edges(const std::vector<double>& values) {
  const std::vector<double> v = finite_sorted(values);
  if (v.empty()) return {};
  double low = v.front(), high = v.back();
  // Equal values: NumPy widens the range by 0.5 either side, and Sturges' width (range / bins) is then 0, so one bin.
  const bool equal = !(high > low);
  if (equal) low -= 0.5, high += 0.5;
  const int bins = equal ? 1 : static_cast<int>(std::ceil(std::log2(static_cast<double>(v.size())))) + 1;
  std::vector<double> edges(static_cast<std::size_t>(bins + 1));
  for (int k = 0; k <= bins; ++k) edges[static_cast<std::size_t>(k)] = low + (high - low) * k / bins;
  edges.back() = high;
  return edges;
}

std::vector<long> bin_counts(const std::vector<double>& values, const std::vector<double>& edges) {
  if (edges.size() < 2) return {};
  std::vector<long> counts(edges.size() - 1, 0);
  for (double x : values) {
    if (!std::isfinite(x) || x < edges.front() || x > edges.back()) continue;
    // The bin whose half-open [e_k, e_k+1) holds x; the largest edge belongs to the last bin.
    auto k = static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), x) - edges.begin());
    k = std::min(k == 0 ? 0 : k - 1, counts.size() - 1);
    ++counts[k];
  }
  return counts;
}

}  // namespace emff::ensemble
