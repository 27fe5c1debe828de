#pragma once

// The seam between the pipeline and the leg models: one frame of markers in, every chain solved.

#include <span>
#include <vector>

#include "protocol/marker.hpp"
#include "server/stream_types.hpp"

namespace legik::server {

class FrameSolver {
 public:
  virtual ~FrameSolver() = default;
  //! The chains solved, fixed at construction (hello's `chains`).
  [[nodiscard]] virtual const std::vector<ChainInfo>& chains() const noexcept = 0;
  //! Solves one frame (markers indexed as the stream's labels) into `out` (one per chain, sized
  //! by the caller from chains()). Never throws, never allocates.
  virtual void solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept = 0;
  //! Forgets warm-start state (after a seek or a loop).
  virtual void reset() noexcept {}
  //! A dry run: solves `markers` into `scratch` (sized like solve()'s `out`) and leaves the
  //! solver exactly as it was, so that the next solve() gives what it would have given without
  //! it. The pipeline calls it shortly before a frame is due (PipelineOptions::prewarm_us) to
  //! bring the solve's code and data into the caches. Never throws, never allocates. Default:
  //! nothing (a solver that cannot undo its state does not warm).
  virtual void warm(std::span<const Marker> markers, std::vector<ChainFrame>& scratch) noexcept {
    (void)markers;
    (void)scratch;
  }
  //! True while the solver still collects its live calibration (its chains are not solved yet).
  [[nodiscard]] virtual bool calibrating() const noexcept { return false; }
};

}  // namespace legik::server
