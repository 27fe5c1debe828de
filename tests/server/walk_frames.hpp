#pragma once

// Published frames for the avatar-output tests: the synthetic walk's true hip, knee, ankle and
// toe centres (Z up) as the two leg chains of the thesis model, with the walk's markers.

#include <string>
#include <vector>

#include "server/stream_types.hpp"
#include "solver/synthetic_trial.hpp"

namespace legik::test {

inline const Trial& walk_trial() {
  static const Trial trial = [] {
    SynthOptions o;
    o.seconds = 1.0;
    return make_synthetic_trial(o);
  }();
  return trial;
}

//! The stream's two leg chains (thesis roles).
inline std::vector<server::ChainInfo> leg_chains() {
  std::vector<server::ChainInfo> chains(2);
  chains[0].name = "left";
  chains[1].name = "right";
  for (server::ChainInfo& c : chains) c.roles = {"origin", "knee", "heel", "toe"};
  return chains;
}

//! Frame `seq` of the walk (wrapping around), solved.
inline server::FrameRecord walk_frame(std::uint64_t seq) {
  const Trial& trial = walk_trial();
  server::FrameRecord f;
  f.seq = seq;
  f.source_frame = static_cast<std::int64_t>(seq);
  f.chains.resize(2);
  const auto k = static_cast<std::size_t>(seq % trial.frame_count);
  for (std::size_t leg = 0; leg < 2; ++leg) {
    const std::string s = leg == 0 ? "L" : "R";
    server::ChainFrame& c = f.chains[leg];
    c.joint_count = 4;
    c.status = SolveStatus::Converged;
    std::size_t j = 0;
    for (const char* name : {"HJC", "KJC", "AJC", "TJC"}) c.pos[j++] = to_vec(trial.frame(k)[*trial.find(s + name)]);
  }
  f.markers = trial.frame(k);
  return f;
}

//! Two subjects' leg chains: "A" (chains 0, 1) then "B" (chains 2, 3), thesis roles.
inline std::vector<server::ChainInfo> two_subject_chains() {
  std::vector<server::ChainInfo> chains;
  for (const char* name : {"A", "B"}) {
    for (server::ChainInfo c : leg_chains()) {
      c.subject = name;
      chains.push_back(c);
    }
  }
  return chains;
}

//! Frame `seq` of two people: A walks the walk, B the same walk `b_offset` metres away (source
//! axes); the markers are A's.
inline server::FrameRecord two_subject_frame(std::uint64_t seq, const Vec3& b_offset) {
  server::FrameRecord f = walk_frame(seq);
  f.chains.resize(4);
  for (std::size_t leg = 0; leg < 2; ++leg) {
    f.chains[2 + leg] = f.chains[leg];
    for (std::size_t j = 0; j < f.chains[leg].joint_count; ++j) f.chains[2 + leg].pos[j] += b_offset;
  }
  return f;
}

}  // namespace legik::test
