#pragma once
// Summary statistics of an error array, as evo computes them (numpy): rmse = sqrt(mean(e^2)),
// std is the population standard deviation (ddof = 0), median the middle value or the mean of
// the two middle values, sse = sum(e^2).

#include <cstddef>
#include <span>

namespace agrivo {

struct ErrorStatistics {
  double rmse = 0.0;      ///< sqrt(sse / count)
  double mean = 0.0;      ///< arithmetic mean
  double median = 0.0;    ///< middle value (mean of the two middle values for an even count)
  double std = 0.0;       ///< population standard deviation sqrt(mean((e - mean)^2))
  double min = 0.0;       ///< smallest value
  double max = 0.0;       ///< largest value
  double sse = 0.0;       ///< sum of squares
  std::size_t count = 0;  ///< number of values; all fields are 0 when count is 0
};

/// Statistics of `errors` (all zero for an empty array).
ErrorStatistics computeStatistics(std::span<const double> errors);

}  // namespace agrivo
