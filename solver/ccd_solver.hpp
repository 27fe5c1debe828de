#pragma once

#include <string_view>

#include "solver/iterative_solver.hpp"

namespace legik {

//! Cyclic coordinate descent, the thesis's future-work baseline: one iteration sweeps the joints
//! from the last to the root, rotating the sub-chain about each joint (a hinge about its axis
//! only) so that the tip points at the target, clamping that joint's segment to its constraint; a final root-outward pass
//! re-applies every constraint (the rotations can move children out of theirs).
class CcdSolver final : public IterativeSolver {
 public:
  explicit CcdSolver(const SolverOptions& options) noexcept : IterativeSolver(options) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "ccd"; }

 private:
  void iterate(const Chain& chain, const ChainTargets& targets) noexcept override;
  //! The rotation about joint i that turns the tip toward the target (about the hinge axis only
  //! for a Hinge joint).
  [[nodiscard]] Quat joint_rotation(const Chain& chain, const ChainTargets& targets, std::size_t i,
                                    const Vec3& reference) const noexcept;
};

}  // namespace legik
