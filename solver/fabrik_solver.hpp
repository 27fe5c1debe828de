#pragma once

#include <string_view>

#include "solver/iterative_solver.hpp"

namespace legik {

//! FABRIK (Aristidou & Lasenby 2011): a forward pass from the target to the root, then a backward
//! pass from the root that places every joint as parent + constrained direction * length, so
//! lengths are exact and the constraints hold after every iteration (they are applied in the
//! backward pass only; the forward pass is unconstrained).
class FabrikSolver final : public IterativeSolver {
 public:
  explicit FabrikSolver(const SolverOptions& options) noexcept : IterativeSolver(options) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "fabrik"; }

 private:
  void iterate(const Chain& chain, const ChainTargets& targets) noexcept override;
};

}  // namespace legik
