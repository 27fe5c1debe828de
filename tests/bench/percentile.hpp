#pragma once

// The nearest-rank percentile the bench tools report (p in [0, 1]; 0 for no samples).

#include <algorithm>
#include <cstddef>
#include <vector>

namespace legik::bench {

[[nodiscard]] inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(k, v.size() - 1)];
}

}  // namespace legik::bench
