#pragma once

// Internal to legik_solver: the interface behind LegTracker and helpers shared by the models.

#include <algorithm>
#include <array>
#include <chrono>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "solver/leg_model.hpp"
#include "solver/rigid_fit.hpp"

namespace legik {

class LegModelImpl {
 public:
  LegModelImpl(const LegModelConfig& config, LegMarkerSet set, std::string description)
      : config_(config), set_(std::move(set)), description_(std::move(description)) {}
  virtual ~LegModelImpl() = default;
  LegModelImpl(const LegModelImpl&) = delete;
  LegModelImpl& operator=(const LegModelImpl&) = delete;

  [[nodiscard]] virtual MarkerNeeds needs() const noexcept = 0;
  //! Resolves the stream's labels and builds the per-leg solvers (throws on bad config).
  virtual void setup(std::span<const std::string> labels) = 0;
  //! Every point of a trial resolved as `r` that must be visible in a calibration frame.
  [[nodiscard]] virtual std::vector<std::size_t> calibration_markers(
      const ResolvedMarkerSet& r) const = 0;
  //! Points a calibration frame should show as well where the trial has enough such frames (the
  //! window is then drawn from those); otherwise the window needs calibration_markers only.
  [[nodiscard]] virtual std::vector<std::size_t> preferred_calibration_markers(
      const ResolvedMarkerSet& r) const {
    (void)r;
    return {};
  }
  virtual void calibrate(const Trial& trial, const ResolvedMarkerSet& r,
                         const WindowFrames& window) = 0;
  virtual void solve(std::span<const Marker> frame, FrameResult& out) noexcept = 0;
  virtual void reset() noexcept = 0;
  //! Solver::save_state / restore_state for the whole model: what one solve leaves for the next
  //! (each leg's solver state, targets and result, and the model's own, e.g. the toe's last
  //! position for its velocity).
  virtual void save_state() noexcept = 0;
  virtual void restore_state() noexcept = 0;

  LegModelConfig config_;
  LegMarkerSet set_;
  std::string description_;
  std::array<LegLayout, 2> layouts_;
  bool calibrated_ = false;
  std::size_t prior_samples_ = 0;
  std::string calibration_note_;  //!< how calibration placed what no marker marks (cluster model)
};

[[nodiscard]] std::unique_ptr<LegModelImpl> make_thesis_model(const LegModelConfig& config,
                                                              LegMarkerSet set,
                                                              std::string description);
[[nodiscard]] std::unique_ptr<LegModelImpl> make_tracked_model(const LegModelConfig& config,
                                                               LegMarkerSet set,
                                                               std::string description);
[[nodiscard]] std::unique_ptr<LegModelImpl> make_cluster_model(const LegModelConfig& config,
                                                               LegMarkerSet set,
                                                               std::string description);

//! The marker at `index` of `frame` as a vector; NaN when absent or out of range.
[[nodiscard]] inline Vec3 marker_at(std::span<const Marker> frame, std::size_t index) noexcept {
  if (index >= frame.size()) return Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  return to_vec(frame[index]);
}

//! Pelvis frame (columns: lateral left->right, forward, up) from a left and a right point and
//! the world's up direction. False when a point is missing or the points are vertical.
[[nodiscard]] bool pelvis_frame(const Vec3& left, const Vec3& right, const Vec3& up,
                                Mat3& frame) noexcept;

//! The hip joint centre by the regression of Bell, Pedersen & Brand (1990, J Biomech 23:617;
//! the form Davis et al. 1991 and Plug-in Gait build on): from the mid-ASIS point, 36 % of the
//! inter-ASIS width lateral, 19 % posterior and 30 % inferior, in the pelvis axes. `back` is the
//! mean of the pelvis's back markers (sacrum, PSIS); when it is not finite the forward axis comes
//! from `up` (the world's up direction) instead, which ignores the pelvis's tilt. `axes` gets the
//! pelvis axes (columns lateral left->right, forward, up). NaN when an ASIS is missing.
[[nodiscard]] Vec3 regression_hip_centre(const Vec3& left_asis, const Vec3& right_asis, const Vec3& back,
                                         const Vec3& up, LegSide side, Mat3& axes) noexcept;

//! The solver options of a chain whose only observations are its root (hip centre) and tip
//! (ankle centre), both rigid-body estimates, with the bend from the seed (the tracked and the
//! cluster model): lsq must meet the tip as the other solvers do, so its tip weight is raised to
//! 1e4. (The library default of 1e2 is tuned for thesis chains with several observed markers;
//! with it LM trades tip error for the temporal prior here: knee-marker mean 3.6 cm instead of
//! 1.5 cm on PiG_Motion3_FF.)
[[nodiscard]] inline SolverOptions tracked_solver_options(SolverOptions options) noexcept {
  options.lsq_tip_weight = std::max(options.lsq_tip_weight, 1e4);
  return options;
}

//! The IK part of one leg: its chain, solver instance and per-frame scratch (all sized at setup).
struct LegSolve {
  Chain chain;
  std::unique_ptr<Solver> solver;
  ChainTargets targets;
  ChainResult result;
  ChainTargets saved_targets;
  ChainResult saved_result;
  void save_state() noexcept {
    if (solver) solver->save_state();
    saved_targets = targets;
    saved_result = result;
  }
  void restore_state() noexcept {
    if (solver) solver->restore_state();
    targets = saved_targets;
    result = saved_result;
  }
  //! Copies the chain result's joints, status, iterations, residual and time into `out`.
  void copy_to(LegResult& out) const noexcept {
    out.joint_count = chain.joint_count;
    out.joints = result.joints;
    out.status = result.status;
    out.iterations = result.iterations;
    out.residual = result.residual;
    out.solve_us = result.solve_us;
  }
};

//! The hip -> knee -> ankle chain of the tracked and cluster models: named after the side, a ball
//! knee, its solver made from the config's algorithm (tracked_solver_options). Lengths are set at
//! calibration.
void setup_hip_ankle_chain(LegSolve& leg, LegSide side, const LegModelConfig& config);

//! The markers at `idx` of `frame` (NaN where absent), in the first idx.size() slots of `out`.
void gather_markers(std::span<const Marker> frame, const std::vector<std::size_t>& idx, JointArray<Vec3>& out) noexcept;

//! The rigid template of the cluster `idx` over the window's frames (build_template).
[[nodiscard]] RigidTemplate cluster_template(const Trial& trial, const std::vector<std::size_t>& idx,
                                             const WindowFrames& window);

//! Seeds the iterative solvers of a hip -> knee -> ankle chain with the knee on the hip-ankle
//! circle toward targets.pole (the iterative solvers do not read the pole themselves); no seed
//! when the pole is along the hip-ankle line.
void seed_from_pole(LegSolve& leg) noexcept;

//! Marks every leg of `out` invalid (no pose: NaN joints and estimates).
void mark_invalid(LegResult& leg, std::size_t joints, std::size_t points) noexcept;

//! Microseconds since `start`.
[[nodiscard]] inline double elapsed_us(std::chrono::steady_clock::time_point start) noexcept {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace legik
