#pragma once

// Test fakes for the server pipeline: a publisher that keeps what it was given and a frame
// solver that "solves" each chain by copying its markers (so results are predictable).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "server/frame_solver.hpp"
#include "server/source_frame.hpp"

namespace legik::test {

class RecordingPublisher final : public server::FramePublisher {
 public:
  void publish(const server::FrameRecord& frame) override { frames.push_back(frame); }
  void warm(const server::FrameRecord& frame) noexcept override {
    ++warms;
    warmed_seq = frame.seq;
  }
  std::vector<server::FrameRecord> frames;
  int warms = 0;
  std::uint64_t warmed_seq = 0;
};

//! Chain c uses markers [c * joints, (c + 1) * joints): each joint is placed at its marker; a
//! chain with any missing marker is InvalidInput. `degrade_chain` reports Degraded for that chain.
class CopyingSolver final : public server::FrameSolver {
 public:
  CopyingSolver(std::size_t chains, std::size_t joints) : joints_(joints) {
    for (std::size_t c = 0; c < chains; ++c) {
      server::ChainInfo info;
      info.name = "chain" + std::to_string(c);
      for (std::size_t j = 0; j < joints; ++j) info.joints.push_back("M" + std::to_string(c * joints + j));
      chains_.push_back(info);
    }
  }
  const std::vector<server::ChainInfo>& chains() const noexcept override { return chains_; }
  void solve(std::span<const Marker> markers, std::vector<server::ChainFrame>& out) noexcept override {
    if (busy_us > 0.0) {
      const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double, std::micro>(busy_us);
      while (std::chrono::steady_clock::now() < until) {
      }
    }
    for (std::size_t c = 0; c < out.size(); ++c) {
      auto& ch = out[c];
      ch.joint_count = joints_;
      ch.status = c == degrade_chain ? SolveStatus::Degraded : SolveStatus::Converged;
      for (std::size_t j = 0; j < joints_; ++j) {
        const std::size_t k = c * joints_ + j;
        const Marker m = k < markers.size() ? markers[k] : Marker::missing();
        if (!m.valid()) ch.status = SolveStatus::InvalidInput;
        ch.pos[j] = to_vec(m);
        ch.measured[j] = to_vec(m);
      }
    }
  }
  void reset() noexcept override { ++resets; }
  void warm(std::span<const Marker> markers, std::vector<server::ChainFrame>& scratch) noexcept override {
    ++warms;
    warmed_markers.assign(markers.begin(), markers.end());
    solve(markers, scratch);
  }
  std::size_t degrade_chain = 99;
  double busy_us = 0.0;  //!< each solve() takes at least this long
  int resets = 0;
  int warms = 0;
  std::vector<Marker> warmed_markers;

 private:
  std::size_t joints_;
  std::vector<server::ChainInfo> chains_;
};

}  // namespace legik::test
