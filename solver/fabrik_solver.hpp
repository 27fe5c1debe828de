#pragma once

#include <string_view>

#include "solver/iterative_solver.hpp"

namespace legik {

//! FABRIK (Aristidou & Lasenby 2011): a forward pass from the target to the root, then a backward
//! pass from the root that places every joint as parent + constrained direction * length, so
//! lengths are exact and the constraints hold after every iteration (they are applied in the
//! backward pass; the forward pass applies their approximate inverse). At a Hinge joint the backward
//! pass turns the knee about the line from its parent joint to its child joint so that the child
//! segment lies in the hinge plane exactly (the closed-form two-bone hinge condition) instead of
//! projecting the child, which would stall.
class FabrikSolver final : public IterativeSolver {
 public:
  explicit FabrikSolver(const SolverOptions& options) noexcept : IterativeSolver(options) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "fabrik"; }

 private:
  void iterate(const Chain& chain, const ChainTargets& targets) noexcept override;
  //! The direction of segment i (whose end is a Hinge joint) that satisfies the hinge.
  Vec3 hinge_step(const Chain& chain, const ChainTargets& targets, std::size_t i,
                  const Vec3& u) noexcept;
};

}  // namespace legik
