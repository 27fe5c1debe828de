#pragma once

// A two-chain stream (left/right, thesis 4-marker chains) and a frame to publish, shared by the
// server unit tests.

#include <cmath>
#include <limits>

#include "server/stream_types.hpp"

namespace legik::test {

inline server::StreamInfo two_chain_stream(double rate_hz = 120.0) {
  server::StreamInfo info;
  info.session = "test-session";
  info.source = {"synthetic", "unit test", rate_hz};
  info.up = "+z";
  info.chains.push_back({"left", "thesis", "fabrik", "unconstrained",
                         {"LASI", "LKNE", "LHEE", "LTOE"}, {"LASI", "LTOE"}, {"origin", "knee", "heel", "toe"},
                         "plug-in-gait", ""});
  info.chains.push_back({"right", "thesis", "fabrik", "unconstrained",
                         {"RASI", "RKNE", "RHEE", "RTOE"}, {"RASI", "RTOE"}, {"origin", "knee", "heel", "toe"},
                         "plug-in-gait", ""});
  return info;
}

//! Frame `seq` with chain c joint j at (c, j, seq/1000) and its marker 1 cm above in z;
//! the right heel marker is not seen.
inline server::FrameRecord sample_frame(std::uint64_t seq) {
  server::FrameRecord f;
  f.seq = seq;
  f.source_frame = static_cast<std::int64_t>(seq) + 100;
  f.status = server::FrameStatus::Ok;
  f.t = {1000, 1000, 2000, 3000};
  f.solve_us = 1.5;
  f.total_us = 2.0;
  f.chains.resize(2);
  for (std::size_t c = 0; c < 2; ++c) {
    server::ChainFrame& ch = f.chains[c];
    ch.joint_count = 4;
    ch.status = SolveStatus::Converged;
    ch.iterations = 3;
    ch.residual_m = 1e-5;
    for (std::size_t j = 0; j < 4; ++j) {
      ch.pos[j] = Vec3(static_cast<double>(c), static_cast<double>(j), static_cast<double>(seq) / 1000.0);
      ch.measured[j] = ch.pos[j] + Vec3(0.0, 0.0, 0.01);
    }
  }
  f.chains[1].measured[2] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  return f;
}

}  // namespace legik::test
