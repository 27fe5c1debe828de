#pragma once

#include <array>
#include <vector>

#include "solver/chain.hpp"
#include "tests/bench/percentile.hpp"

namespace legik::bench {

//! A synthetic walking gait at 120 Hz (1 s cycle, pelvis moving forward at 1.2 m/s with a 2 cm
//! bob, legs half a cycle apart): hip swing +-25 degrees, knee 5..60 degrees, foot about 90 degrees
//! to the shank. targets[frame][leg] for one chain layout; the tip is that chain's FK tip.
struct Gait {
  std::vector<std::array<ChainTargets, 2>> frames;
};
[[nodiscard]] Gait make_gait(const Chain& chain, int frame_count);

//! Per-frame times and counts, summarised as the benchmark's counters.
struct FrameStats {
  std::vector<double> frame_us;   //!< both legs
  std::vector<int> iterations;    //!< per leg solve
  double max_residual = 0.0;      //!< metres, over every leg solve
  double sum_residual = 0.0;
  int solves = 0;
  int converged = 0;
};


}  // namespace legik::bench
