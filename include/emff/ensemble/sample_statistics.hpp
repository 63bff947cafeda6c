#pragma once
/// The statistics an ensemble reports of one metric over its samples: mean, standard deviation, quantiles and a
/// histogram whose bins come from the data. The conventions are NumPy's, so that a user's own post-processing of the
/// same numbers agrees: quantiles by linear interpolation between order statistics (numpy.quantile's default), the
/// standard deviation with n − 1 (ddof = 1), and Sturges' bin count over [min, max] (numpy.histogram_bin_edges with
/// bins = "sturges").
#include <vector>

namespace emff::ensemble {

struct SampleStatistics {
  long count = 0;  ///< finite values summarized (non-finite ones are left out and counted by the caller)
  double mean = 0.0, standard_deviation = 0.0;
  double q05 = 0.0, q50 = 0.0, q95 = 0.0;  ///< the 5 %, 50 % and 95 % quantiles
  double min = 0.0, max = 0.0;
};

/// Of the finite entries of `values`; count 0 (and zeros) when there are none, standard deviation 0 for one.
SampleStatistics sample_statistics(const std::vector<double>& values);

/// The q-quantile (q in [0, 1]) of sorted finite values: (n − 1) q between order statistics, interpolated.
double quantile_of_sorted(const std::vector<double>& sorted, double q);

/// Bin edges over [min, max] of the finite entries: ⌈log2 n⌉ + 1 equal bins (Sturges); one bin of width 1 about
/// equal values (a single one included), as NumPy does; empty for no values.
std::vector<double> data_bin_edges(const std::vector<double>& values);

/// How many of the finite entries fall in each bin of `edges` (the last bin closed on the right, as numpy.histogram).
std::vector<long> bin_counts(const std::vector<double>& values, const std::vector<double>& edges);

}  // namespace emff::ensemble
