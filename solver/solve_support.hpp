#pragma once

#include <chrono>
#include <cstdint>

#if defined(__x86_64__)
#include <x86intrin.h>
#endif

#include "solver/chain.hpp"
#include "solver/solver.hpp"
#include "solver/types.hpp"

namespace legik {

//! Helpers shared by the solvers: input checks, seeding, warm start, timing. All noexcept and
//! allocation-free.

//! steady_clock now, in nanoseconds.
[[nodiscard]] inline std::int64_t steady_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

//! What Stopwatch counts: the x86-64 time-stamp counter where the CPU says it is invariant (it
//! ticks at a constant rate in every power state), else steady_clock nanoseconds.
struct TickRate {
  bool tsc = false;
  double us_per_tick = 1e-3;
};
//! Measured once, at start-up (solve_support.cpp): TSC ticks against steady_clock over 1 ms.
[[nodiscard]] const TickRate& tick_rate() noexcept;

//! Times one solve (ChainResult::solve_us). Reading the TSC costs about 11 ns on this project's
//! VM against 28 ns for steady_clock (kvm-clock through the vDSO); two reads per leg solve were a
//! sixth of the analytic solver's time (docs/benchmarks.md).
class Stopwatch {
 public:
  Stopwatch() noexcept : rate_(tick_rate()), start_(ticks(rate_)) {}
  [[nodiscard]] double elapsed_us() const noexcept {
    const std::uint64_t now = ticks(rate_);
    return now > start_ ? static_cast<double>(now - start_) * rate_.us_per_tick : 0.0;
  }

 private:
  [[nodiscard]] static std::uint64_t ticks(const TickRate& rate) noexcept {
#if defined(__x86_64__)
    if (rate.tsc) return __rdtsc();
#endif
    return static_cast<std::uint64_t>(steady_ns());
  }

  const TickRate& rate_;
  std::uint64_t start_;
};

//! SolverOptions::deadline_us has passed on a solve's stopwatch (never when deadline_us <= 0).
[[nodiscard]] inline bool deadline_passed(const SolverOptions& options,
                                          const Stopwatch& clock) noexcept {
  return options.deadline_us > 0.0 && clock.elapsed_us() >= options.deadline_us;
}

//! A rotation within 1e-6 (finite, orthonormal, determinant +1).
[[nodiscard]] bool frame_valid(const Mat3& frame) noexcept;
//! The chain is valid, root, tip and frame are usable.
[[nodiscard]] bool inputs_valid(const Chain& chain, const ChainTargets& targets) noexcept;
//! Fills `out` for an unusable input: NaN joints and residual, InvalidInput, no iterations.
SolveStatus fail_invalid(ChainResult& out, const Stopwatch& clock) noexcept;
//! Records the pose, residual, status and time; unused joint slots become NaN.
SolveStatus finish(const Chain& chain, const JointArray<Vec3>& joints, SolveStatus status,
                   int iterations, double residual, const Stopwatch& clock,
                   ChainResult& out) noexcept;

//! The rest pose in world directions (Chain::rest_directions rotated by the frame, or the
//! straight-bent default).
void rest_directions(const Chain& chain, const Mat3& frame, JointArray<Vec3>& directions) noexcept;
//! Every segment along root -> tip (rest pose when the tip is at the root).
void straight_toward(const Chain& chain, const ChainTargets& targets,
                     JointArray<Vec3>& directions) noexcept;
//! The unreachable shortcut: straight toward the target, constrained, placed; returns the
//! residual.
double solve_straight(const Chain& chain, const ChainTargets& targets,
                      JointArray<Vec3>& directions, JointArray<Vec3>& joints) noexcept;
//! Turns the pose rigidly about the root (the smallest rotation) so that its root -> tip line
//! points at targets.tip; unchanged when either line is (nearly) zero or the target is NaN.
void aim_at_target(const Chain& chain, const ChainTargets& targets,
                   JointArray<Vec3>& directions) noexcept;
//! Applies every segment's constraint, root outward.
void constrain_all(const Chain& chain, const Mat3& frame, JointArray<Vec3>& directions) noexcept;
//! Smallest distance from the root the tip can reach (0 when the chain can fold onto its root).
[[nodiscard]] double min_reach(const Chain& chain) noexcept;

//! The previous frames' poses, kept as directions in chain-frame coordinates so they turn with the
//! frame (pelvis). Only converged solves are kept; a solve that did not converge clears the
//! history.
class WarmStart {
 public:
  enum class Mode {
    //! The last converged pose as it was.
    Previous,
    //! The iterative solvers' start: the last converged pose, extrapolated at constant angular
    //! velocity per segment when the two previous solves both converged (each segment turned
    //! again by its turn between those two frames), then rotated rigidly about the new root so
    //! that its root -> tip line points at the new target.
    Predicted,
  };

  explicit WarmStart(Mode mode = Mode::Previous) noexcept : mode_(mode) {}
  void store(const Chain& chain, const Mat3& frame, const JointArray<Vec3>& directions,
             bool converged) noexcept;
  //! The start pose in world directions, if there is a kept pose whose tip, placed from the new
  //! root, lands within `reseed_distance` of the new target (the prediction is dropped for the
  //! plain last pose when it misses; false when that misses too).
  [[nodiscard]] bool load(const Chain& chain, const ChainTargets& targets, double reseed_distance,
                          JointArray<Vec3>& directions) const noexcept;
  void reset() noexcept { history_ = 0; }

 private:
  //! directions = frame * local; true when the placed tip is within `reseed_distance` of the
  //! target (Predicted: then re-aimed at the target).
  bool place(const Chain& chain, const ChainTargets& targets, double reseed_distance,
             const JointArray<Vec3>& local, JointArray<Vec3>& directions) const noexcept;

  Mode mode_;
  JointArray<Vec3> local_{};    //!< last converged pose
  JointArray<Vec3> earlier_{};  //!< the converged pose before it (Predicted only)
  std::size_t joint_count_ = 0;
  int history_ = 0;             //!< consecutive converged poses kept, 0..2
};

//! The start pose: targets.seed when given and usable, else the warm start (when enabled and not
//! drifted), else the rest pose. Returns where it came from.
enum class SeedSource { Seed, Warm, Rest };
SeedSource initial_directions(const Chain& chain, const ChainTargets& targets,
                              const SolverOptions& options, const WarmStart& warm,
                              JointArray<Vec3>& directions) noexcept;

}  // namespace legik
