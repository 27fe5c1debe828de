#pragma once

// FrameSolver over the leg models (solver/leg_model.hpp): both legs of a LegTracker calibrated
// once from a trial, then solved per frame.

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

class LegTrackerSolver final : public FrameSolver {
 public:
  //! Builds the tracker for the labels of `trial` and calibrates it from `trial` over `window`.
  //! Throws std::invalid_argument naming a missing label or unusable calibration data.
  LegTrackerSolver(const LegModelConfig& config, const Trial& trial, const CalibrationWindow& window);
  ~LegTrackerSolver() override;

  [[nodiscard]] const std::vector<ChainInfo>& chains() const noexcept override { return chains_; }
  void solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept override;
  void reset() noexcept override;
  //! What marker set the tracker uses and why.
  [[nodiscard]] const std::string& marker_set_description() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<ChainInfo> chains_;
  //! [leg][joint]: stream marker index measured against that joint, or npos.
  std::array<std::vector<std::size_t>, 2> measured_index_;
};

}  // namespace legik::server
