#pragma once

#include <chrono>

#include "solver/chain.hpp"
#include "solver/solver.hpp"
#include "solver/types.hpp"

namespace legik {

//! Helpers shared by the solvers: input checks, seeding, warm start, timing. All noexcept and
//! allocation-free.

//! Times one solve with the steady clock.
class Stopwatch {
 public:
  Stopwatch() noexcept : start_(std::chrono::steady_clock::now()) {}
  [[nodiscard]] double elapsed_us() const noexcept {
    return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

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
//! Applies every segment's constraint, root outward.
void constrain_all(const Chain& chain, const Mat3& frame, JointArray<Vec3>& directions) noexcept;
//! Smallest distance from the root the tip can reach (0 when the chain can fold onto its root).
[[nodiscard]] double min_reach(const Chain& chain) noexcept;

//! The previous frame's pose, kept as directions in chain-frame coordinates so it turns with the
//! frame (pelvis).
class WarmStart {
 public:
  void store(const Chain& chain, const Mat3& frame, const JointArray<Vec3>& directions,
             bool converged) noexcept;
  //! The stored pose in world directions, if there is one that converged and whose tip lands
  //! within `reseed_distance` of the new target.
  [[nodiscard]] bool load(const Chain& chain, const ChainTargets& targets, double reseed_distance,
                          JointArray<Vec3>& directions) const noexcept;
  void reset() noexcept { valid_ = false; }

 private:
  JointArray<Vec3> local_{};
  std::size_t joint_count_ = 0;
  bool valid_ = false;
};

//! The start pose: targets.seed when given and usable, else the warm start (when enabled and not
//! drifted), else the rest pose. Returns where it came from.
enum class SeedSource { Seed, Warm, Rest };
SeedSource initial_directions(const Chain& chain, const ChainTargets& targets,
                              const SolverOptions& options, const WarmStart& warm,
                              JointArray<Vec3>& directions) noexcept;

}  // namespace legik
