#include "solver/solve_support.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"

namespace legik {

namespace {

constexpr double kRestBendRad = 10.0 * std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

bool frame_valid(const Mat3& frame) noexcept {
  if (!frame.allFinite()) return false;
  if (!(frame.transpose() * frame).isApprox(Mat3::Identity(), 1e-6)) return false;
  return frame.determinant() > 0.0;
}

bool inputs_valid(const Chain& chain, const ChainTargets& targets) noexcept {
  return chain.valid() && all_finite(targets.root) && all_finite(targets.tip) &&
         frame_valid(targets.frame);
}

SolveStatus fail_invalid(ChainResult& out, const Stopwatch& clock) noexcept {
  out.joints.fill(Vec3::Constant(kNaN));
  out.status = SolveStatus::InvalidInput;
  out.iterations = 0;
  out.residual = kNaN;
  out.solve_us = clock.elapsed_us();
  return out.status;
}

SolveStatus finish(const Chain& chain, const JointArray<Vec3>& joints, SolveStatus status,
                   int iterations, double residual, const Stopwatch& clock,
                   ChainResult& out) noexcept {
  for (std::size_t i = 0; i < kMaxChainJoints; ++i) {
    out.joints[i] = i < chain.joint_count ? joints[i] : Vec3::Constant(kNaN);
  }
  out.status = status;
  out.iterations = iterations;
  out.residual = residual;
  out.solve_us = clock.elapsed_us();
  return status;
}

void rest_directions(const Chain& chain, const Mat3& frame, JointArray<Vec3>& directions) noexcept {
  if (chain.has_rest) {
    for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
      directions[i] = (frame * chain.rest_directions[i]).normalized();
    }
    return;
  }
  JointArray<Vec2> swings;
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const bool bent = chain.kinds[i] == JointKind::Hinge;
    // A hinge bends backward by kRestBendRad; the segment before it leans forward by half of it.
    const bool before_hinge = i + 2 < chain.joint_count && chain.kinds[i + 1] == JointKind::Hinge;
    swings[i] = Vec2(0.0, bent ? -kRestBendRad : (before_hinge ? 0.5 * kRestBendRad : 0.0));
  }
  directions_from_swings(chain, frame, swings, directions);
}

void straight_toward(const Chain& chain, const ChainTargets& targets,
                     JointArray<Vec3>& directions) noexcept {
  const Vec3 v = targets.tip - targets.root;
  const double n = v.norm();
  if (n < 1e-12) {
    rest_directions(chain, targets.frame, directions);
    return;
  }
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) directions[i] = v / n;
}

void constrain_all(const Chain& chain, const Mat3& frame, JointArray<Vec3>& directions) noexcept {
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const Vec3 reference = segment_reference(directions, i, frame);
    directions[i] = constrain_direction(chain, i, directions[i], reference, frame);
  }
}

double min_reach(const Chain& chain) noexcept {
  double longest = 0.0;
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    longest = std::max(longest, chain.lengths[i]);
  }
  return std::max(0.0, 2.0 * longest - chain.reach());
}

void WarmStart::store(const Chain& chain, const Mat3& frame, const JointArray<Vec3>& directions,
                      bool converged) noexcept {
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    local_[i] = frame.transpose() * directions[i];
  }
  joint_count_ = chain.joint_count;
  valid_ = converged;
}

bool WarmStart::load(const Chain& chain, const ChainTargets& targets, double reseed_distance,
                     JointArray<Vec3>& directions) const noexcept {
  if (!valid_ || joint_count_ != chain.joint_count) return false;
  Vec3 tip = targets.root;
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    directions[i] = targets.frame * local_[i];
    tip += directions[i] * chain.lengths[i];
  }
  return (tip - targets.tip).norm() <= reseed_distance;
}

SeedSource initial_directions(const Chain& chain, const ChainTargets& targets,
                              const SolverOptions& options, const WarmStart& warm,
                              JointArray<Vec3>& directions) noexcept {
  if (targets.has_seed && directions_from_joints(chain, targets.seed, directions)) {
    return SeedSource::Seed;
  }
  if (options.warm_start && warm.load(chain, targets, options.reseed_distance, directions)) {
    return SeedSource::Warm;
  }
  rest_directions(chain, targets.frame, directions);
  return SeedSource::Rest;
}

}  // namespace legik
