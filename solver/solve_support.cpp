#include "solver/solve_support.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#if defined(__x86_64__)
#include <cpuid.h>
#endif

#include "solver/constraints.hpp"
#include "solver/forward_kinematics.hpp"

namespace legik {

namespace {

constexpr double kRestBendRad = 10.0 * std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTinyLength = 1e-9;  // metres: no direction to re-aim from or at

TickRate measure_tick_rate() noexcept {
  TickRate rate;
#if defined(__x86_64__)
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (__get_cpuid(0x80000007, &eax, &ebx, &ecx, &edx) == 0 || (edx & (1U << 8)) == 0) return rate;
  // One (steady ns, TSC) pair: the TSC read between two clock reads, from the tightest of five
  // tries, so a preemption at either end does not skew the rate.
  const auto sample = [](std::int64_t& ns, std::uint64_t& tsc) {
    std::int64_t best = std::numeric_limits<std::int64_t>::max();
    for (int i = 0; i < 5; ++i) {
      const std::int64_t a = steady_ns();
      const std::uint64_t t = __rdtsc();
      const std::int64_t b = steady_ns();
      if (b - a < best) {
        best = b - a;
        ns = a + (b - a) / 2;
        tsc = t;
      }
    }
  };
  std::int64_t ns0 = 0, ns1 = 0;
  std::uint64_t tsc0 = 0, tsc1 = 0;
  sample(ns0, tsc0);
  while (steady_ns() - ns0 < 1'000'000) {
  }
  sample(ns1, tsc1);
  if (tsc1 > tsc0 && ns1 > ns0) {
    rate.tsc = true;
    rate.us_per_tick = static_cast<double>(ns1 - ns0) / 1000.0 / static_cast<double>(tsc1 - tsc0);
  }
#endif
  return rate;
}

// Measured before main(), so no solve pays for it.
[[maybe_unused]] const TickRate& kTickRateAtStartUp = tick_rate();

}  // namespace

const TickRate& tick_rate() noexcept {
  static const TickRate rate = measure_tick_rate();
  return rate;
}

bool frame_valid(const Mat3& frame) noexcept {
  // M = frame^T frame must be the identity within 1e-6 in Eigen's isApprox sense
  // (|M - I|^2 <= 1e-12 min(|M|^2, |I|^2), Frobenius), written out over M's six distinct entries.
  // A NaN or infinite entry makes `error` NaN or infinite, which fails the test.
  const Vec3 x = frame.col(0);
  const Vec3 y = frame.col(1);
  const Vec3 z = frame.col(2);
  const double xx = x.squaredNorm();
  const double yy = y.squaredNorm();
  const double zz = z.squaredNorm();
  const double xy = x.dot(y);
  const double xz = x.dot(z);
  const double yz = y.dot(z);
  const double off = 2.0 * (xy * xy + xz * xz + yz * yz);
  const double error =
      (xx - 1.0) * (xx - 1.0) + (yy - 1.0) * (yy - 1.0) + (zz - 1.0) * (zz - 1.0) + off;
  const double size = std::min(xx * xx + yy * yy + zz * zz + off, 3.0);
  if (!(error <= 1e-12 * size)) return false;
  return x.dot(y.cross(z)) > 0.0;  // the determinant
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
  // Bend at every hinge, or at joint 1 when there is none, so that no target on the straight
  // line below the root leaves the iterative solvers without a bend direction.
  bool any_hinge = false;
  for (std::size_t i = 1; i + 1 < chain.joint_count; ++i) {
    any_hinge = any_hinge || chain.kinds[i] == JointKind::Hinge;
  }
  const auto bent = [&](std::size_t joint) {
    return joint + 1 < chain.joint_count &&
           (any_hinge ? chain.kinds[joint] == JointKind::Hinge : joint == 1);
  };
  JointArray<Vec2> swings;
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    // A bent joint turns backward by kRestBendRad; the segment before it leans forward by half.
    swings[i] = Vec2(0.0, bent(i) ? -kRestBendRad : (bent(i + 1) ? 0.5 * kRestBendRad : 0.0));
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

double solve_straight(const Chain& chain, const ChainTargets& targets,
                      JointArray<Vec3>& directions, JointArray<Vec3>& joints) noexcept {
  straight_toward(chain, targets, directions);
  constrain_all(chain, targets.frame, directions);
  place_joints(chain, targets.root, directions, joints);
  return (joints[chain.joint_count - 1] - targets.tip).norm();
}

void constrain_all(const Chain& chain, const Mat3& frame, JointArray<Vec3>& directions) noexcept {
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    if (chain.kinds[i] != JointKind::Hinge && !chain.limits[i].active) continue;  // free ball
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
  if (!converged || joint_count_ != chain.joint_count) history_ = 0;
  joint_count_ = chain.joint_count;
  if (!converged) return;
  const std::size_t segments = chain.joint_count - 1;
  if (mode_ == Mode::Predicted) std::copy_n(local_.begin(), segments, earlier_.begin());
  for (std::size_t i = 0; i < segments; ++i) local_[i] = frame.transpose() * directions[i];
  history_ = std::min(history_ + 1, 2);
}

bool WarmStart::load(const Chain& chain, const ChainTargets& targets, double reseed_distance,
                     JointArray<Vec3>& directions) const noexcept {
  if (history_ == 0 || joint_count_ != chain.joint_count) return false;
  if (mode_ == Mode::Predicted && history_ >= 2) {
    // Each segment turned from earlier_ to local_ in one frame; turning local_ once more by the
    // same rotation (in their common plane) is the reflection of earlier_ about local_.
    JointArray<Vec3> predicted;
    for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
      predicted[i] = (2.0 * earlier_[i].dot(local_[i]) * local_[i] - earlier_[i]).normalized();
    }
    if (place(chain, targets, reseed_distance, predicted, directions)) return true;
  }
  return place(chain, targets, reseed_distance, local_, directions);
}

bool WarmStart::place(const Chain& chain, const ChainTargets& targets, double reseed_distance,
                      const JointArray<Vec3>& local, JointArray<Vec3>& directions) const noexcept {
  Vec3 tip = targets.root;
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    directions[i] = targets.frame * local[i];
    tip += directions[i] * chain.lengths[i];
  }
  if (!((tip - targets.tip).norm() <= reseed_distance)) return false;  // also a NaN target
  if (mode_ == Mode::Predicted) aim_at_target(chain, targets, directions);
  return true;
}

void aim_at_target(const Chain& chain, const ChainTargets& targets,
                   JointArray<Vec3>& directions) noexcept {
  Vec3 tip = targets.root;
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) tip += directions[i] * chain.lengths[i];
  const Vec3 reach = tip - targets.root;
  const Vec3 wanted = targets.tip - targets.root;
  if (!(reach.norm() > kTinyLength && wanted.norm() > kTinyLength)) return;  // also a NaN target
  const Mat3 turn = Quat::FromTwoVectors(reach, wanted).toRotationMatrix();
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    directions[i] = (turn * directions[i]).normalized();
  }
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
