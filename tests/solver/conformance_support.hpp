#pragma once

#include <gtest/gtest.h>

#include "solver/chain.hpp"
#include "solver/solver.hpp"

namespace legik::test {

inline constexpr double kLengthTolerance = 1e-4;      // |dL| <= 0.1 mm after every solve
inline constexpr double kConstraintTolerance = 1e-6;  // radians

[[nodiscard]] ChainTargets make_targets(const Vec3& root, const Mat3& frame, const Vec3& tip);

//! What holds after every solve of every algorithm: root kept, lengths exact, constraints met,
//! finite joints, residual and status consistent with the tolerance.
void expect_pose_invariants(const Chain& chain, const ChainTargets& targets,
                            const ChainResult& result, const SolverOptions& options);

//! The result of an unusable input: InvalidInput and NaN joints.
void expect_invalid(const ChainResult& result);

}  // namespace legik::test
