#pragma once

// FrameSolver over the leg models (solver/leg_model.hpp): both legs of a LegTracker, calibrated
// once from a trial (the replayed recording or a separate calibration trial), or, for a live
// source, from the first fully visible frames of the stream itself (live calibration).

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "server/frame_solver.hpp"

namespace legik {
struct LegModelConfig;
struct CalibrationWindow;
struct Trial;
class LegTracker;
}  // namespace legik

namespace legik::server {

//! Live calibration: how many fully visible frames to collect before calibrating.
struct LiveCalibration {
  double seconds = 3.0;     //!< of fully visible frames at `rate_hz`
  std::size_t frames = 0;   //!< when > 0: this many frames instead of `seconds`
  double rate_hz = 120.0;   //!< the stream's rate (sizes the buffer, becomes the trial's rate)
  std::string source;       //!< names the buffered trial in messages ("natnet 127.0.0.1")
};

//! Upper bound of the live calibration buffer in frames (a config asking for more is refused).
inline constexpr std::size_t kMaxLiveCalibrationFrames = 20000;

class LegTrackerSolver final : public FrameSolver {
 public:
  //! Builds the tracker for `labels` (the stream's) and calibrates it from `calibration` over
  //! `window`. Throws std::invalid_argument naming a missing label or unusable calibration data.
  LegTrackerSolver(const LegModelConfig& config, std::span<const std::string> labels,
                   const Trial& calibration, const CalibrationWindow& window);
  //! Builds the tracker for `labels`, uncalibrated: solve() buffers the first `live` fully
  //! visible frames (preallocated here), publishing every chain as calibrating, then calibrates
  //! from them. Throws std::invalid_argument for a missing label or a buffer out of bounds.
  LegTrackerSolver(const LegModelConfig& config, std::span<const std::string> labels,
                   const LiveCalibration& live);
  ~LegTrackerSolver() override;

  [[nodiscard]] const std::vector<ChainInfo>& chains() const noexcept override { return chains_; }
  void solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept override;
  void reset() noexcept override;
  //! Nothing while calibrating (a frame would enter the calibration buffer).
  void warm(std::span<const Marker> markers, std::vector<ChainFrame>& scratch) noexcept override;
  //! What marker set the tracker uses and why.
  [[nodiscard]] const std::string& marker_set_description() const noexcept;
  [[nodiscard]] bool calibrated() const noexcept;
  [[nodiscard]] bool calibrating() const noexcept override { return !calibrated(); }
  //! Live calibration: frames buffered so far / needed (0 / 0 for a trial-calibrated solver).
  [[nodiscard]] std::size_t calibration_frames() const noexcept;
  [[nodiscard]] std::size_t calibration_frames_needed() const noexcept;
  //! Live calibrations that failed and started collecting again.
  [[nodiscard]] std::size_t calibration_failures() const noexcept;

 private:
  struct Impl;
  void describe_chains(const LegModelConfig& config, std::span<const std::string> labels);
  void collect(std::span<const Marker> markers) noexcept;
  void publish_calibrating(std::span<const Marker> markers, std::vector<ChainFrame>& out) const noexcept;

  std::unique_ptr<Impl> impl_;
  std::vector<ChainInfo> chains_;
  //! [leg][joint]: stream marker index measured against that joint, or npos.
  std::array<std::vector<std::size_t>, 2> measured_index_;
  //! [leg][joint]: index of the model's point estimate of that joint's marker
  //! (LegResult::estimated), or npos.
  std::array<std::vector<std::size_t>, 2> estimate_index_;
};

}  // namespace legik::server
