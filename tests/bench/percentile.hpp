#pragma once

// The nearest-rank percentile the bench tools report (p in [0, 1]; 0 for no samples).

#include <algorithm>
#include <cstddef>
#include <vector>

namespace legik::bench {

template <typename T>
[[nodiscard]] double percentile(std::vector<T> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return static_cast<double>(v[std::min(k, v.size() - 1)]);
}

}  // namespace legik::bench
