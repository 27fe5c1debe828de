#pragma once

// Helpers shared by the C3D tests: synthetic trials and field-by-field comparison.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "protocol/c3d_file.hpp"

namespace legik::test {

//! A deterministic synthetic trial: `points` markers moving on circles, every 7th sample missing.
inline Trial synthetic_trial(std::size_t points, std::size_t frames, std::uint32_t seed = 1) {
  Trial t;
  t.source = "synthetic";
  t.format = "c3d";
  t.rate = 100.0;
  t.first_frame = 1;
  t.frame_count = frames;
  t.units = "mm";
  t.metres_per_unit = 1e-3;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-1.0, 1.0);
  for (std::size_t p = 0; p < points; ++p) t.labels.push_back("M" + std::to_string(p));
  t.markers.resize(points * frames);
  for (std::size_t k = 0; k < frames; ++k) {
    for (std::size_t p = 0; p < points; ++p) {
      if ((k * points + p) % 7 == 3) continue;
      const double a = 0.01 * static_cast<double>(k) + static_cast<double>(p);
      t.markers[k * points + p] = {std::cos(a) + offset(rng), std::sin(a), 0.5 + 0.1 * offset(rng)};
    }
  }
  return t;
}

//! Bitwise-equal floats (NaN equals NaN with the same bits).
inline bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

inline void expect_same_samples(const C3dFile& a, const C3dFile& b) {
  ASSERT_EQ(a.points.size(), b.points.size());
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    const auto& s = a.points[i];
    const auto& r = b.points[i];
    if (!same_bits(s.x, r.x) || !same_bits(s.y, r.y) || !same_bits(s.z, r.z) ||
        !same_bits(s.residual, r.residual)) {
      ++mismatches;
    }
  }
  EXPECT_EQ(mismatches, 0U);
  ASSERT_EQ(a.analog.size(), b.analog.size());
  std::size_t analog_mismatches = 0;
  for (std::size_t i = 0; i < a.analog.size(); ++i) {
    if (!same_bits(a.analog[i], b.analog[i])) ++analog_mismatches;
  }
  EXPECT_EQ(analog_mismatches, 0U);
}

}  // namespace legik::test
