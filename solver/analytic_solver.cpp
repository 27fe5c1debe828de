#include "solver/analytic_solver.hpp"

#include <algorithm>
#include <cmath>

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"
#include "solver/two_bone.hpp"

namespace legik {

namespace {

constexpr double kTiny = 1e-12;
constexpr int kMaxPasses = 4;

}  // namespace

SolveStatus AnalyticSolver::solve(const Chain& chain, const ChainTargets& targets,
                                  ChainResult& out) noexcept {
  const Stopwatch clock;
  if (!inputs_valid(chain, targets)) return fail_invalid(out, clock);
  double residual = 0.0;
  int passes = 1;
  if ((targets.tip - targets.root).norm() >= chain.reach()) {
    residual = solve_straight(chain, targets, directions_, joints_);
  } else {
    const SeedSource source = initial_directions(chain, targets, options_, warm_, directions_);
    if (chain.joint_count == 2) {
      const Vec3 v = targets.tip - targets.root;
      if (v.norm() > kTiny) directions_[0] = v.normalized();
    } else {
      // The tail (foot) may leave its cone relative to the new shank: clamp it and solve again.
      for (passes = 1; passes <= kMaxPasses; ++passes) {
        const Vec3 sub = chain.joint_count == 3 ? targets.tip : sub_target(chain, targets);
        solve_two_bone(chain, targets, sub, source == SeedSource::Rest);
        if (!constrain_tail(chain, targets.frame)) break;
      }
      passes = std::min(passes, kMaxPasses);
    }
    constrain_all(chain, targets.frame, directions_);
    place_joints(chain, targets.root, directions_, joints_);
    residual = (joints_[chain.joint_count - 1] - targets.tip).norm();
  }
  const bool converged = residual <= options_.tolerance;
  warm_.store(chain, targets.frame, directions_, converged);
  return finish(chain, joints_, converged ? SolveStatus::Converged : SolveStatus::Degraded, passes,
                residual, clock, out);
}

bool AnalyticSolver::constrain_tail(const Chain& chain, const Mat3& frame) noexcept {
  bool changed = false;
  for (std::size_t j = 2; j + 1 < chain.joint_count; ++j) {
    const Vec3 clamped = constrain_direction(chain, j, directions_[j], directions_[j - 1], frame);
    changed = changed || (clamped - directions_[j]).norm() > kTiny;
    directions_[j] = clamped;
  }
  return changed;
}

Vec3 AnalyticSolver::sub_target(const Chain& chain, const ChainTargets& targets) noexcept {
  Vec3 tail = Vec3::Zero();
  for (std::size_t j = 2; j + 1 < chain.joint_count; ++j) tail += directions_[j] * chain.lengths[j];
  const double t = tail.norm();
  const Vec3 to_tip = targets.tip - targets.root;
  const double dist = to_tip.norm();
  if (t < kTiny || dist < kTiny) return targets.tip - tail;
  const Vec3 tip_dir = to_tip / dist;
  const Vec3 tail_dir = tail / t;
  const double l0 = chain.lengths[0];
  const double l1 = chain.lengths[1];
  const double d_max = l0 + l1;
  const double d_min = std::abs(l0 - l1);
  const double c = tip_dir.dot(tail_dir);
  const double c_lo = (dist * dist + t * t - d_max * d_max) / (2.0 * t * dist);
  const double c_hi = (dist * dist + t * t - d_min * d_min) / (2.0 * t * dist);
  const double wanted = std::clamp(std::clamp(c, c_lo, c_hi), -1.0, 1.0);
  if (wanted == c) return targets.tip - tail;
  Vec3 side;
  // Forward and up cannot both be collinear with the target direction.
  const bool found = perpendicular_unit(tail_dir, tip_dir, side) ||
                     perpendicular_unit(targets.frame.col(1), tip_dir, side) ||
                     perpendicular_unit(targets.frame.col(2), tip_dir, side);
  if (!found) return targets.tip - tail;
  const Vec3 new_dir = wanted * tip_dir + std::sqrt(std::max(0.0, 1.0 - wanted * wanted)) * side;
  const Quat q = Quat::FromTwoVectors(tail_dir, new_dir);
  for (std::size_t j = 2; j + 1 < chain.joint_count; ++j) {
    directions_[j] = (q * directions_[j]).normalized();
  }
  return targets.tip - t * new_dir;
}

void AnalyticSolver::solve_two_bone(const Chain& chain, const ChainTargets& targets,
                                    const Vec3& sub, bool start_is_rest) noexcept {
  const double l0 = chain.lengths[0];
  const double l1 = chain.lengths[1];
  const Vec3 start_thigh = directions_[0];
  const KneeCircle c = knee_circle(targets.root, sub, l0, l1, start_thigh);
  Vec3 w;
  const bool found =
      (targets.has_pole && perpendicular_unit(targets.pole, c.axis, w)) ||
      (chain.kinds[1] == JointKind::Hinge &&
       hinge_bend(c, l0, l1, targets.frame, hinge_range(chain.limits[1]), w)) ||
      (!start_is_rest && perpendicular_unit(start_thigh, c.axis, w)) ||
      perpendicular_unit(targets.frame.col(1), c.axis, w) ||
      perpendicular_unit(targets.frame.col(2), c.axis, w);
  if (!found) w = Vec3::Zero();  // unreachable: forward and up cannot both be collinear
  const Vec3 knee = targets.root + c.along * c.axis + c.radius * w;
  directions_[0] = (knee - targets.root).normalized();
  const Vec3 reached = targets.root + c.distance * c.axis;
  const Vec3 shank = reached - knee;
  directions_[1] = shank.norm() > kTiny ? Vec3(shank.normalized()) : directions_[0];
}

}  // namespace legik
