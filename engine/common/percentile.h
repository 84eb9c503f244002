#pragma once
// Order statistics of measured samples (timings, errors) for reports and evaluations.

#include <algorithm>
#include <vector>

namespace binpick {

// The q-quantile (0 <= q <= 1) of `samples` by the nearest rank; 0 for no samples. Takes a copy to sort.
inline double Percentile(std::vector<double> samples, double q) {
  if (samples.empty()) return 0.0;
  std::sort(samples.begin(), samples.end());
  const double rank = std::clamp(q, 0.0, 1.0) * static_cast<double>(samples.size() - 1) + 0.5;
  return samples[std::min(samples.size() - 1, static_cast<size_t>(rank))];
}

}  // namespace binpick
