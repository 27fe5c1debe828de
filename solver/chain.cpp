#include "solver/chain.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace legik {

namespace {

enum class ChainProblem { JointCount, Length, LimitAngle, HingeRange, RestDirection };

bool angle_ok(double a, double lo, double hi) noexcept { return std::isfinite(a) && a >= lo && a <= hi; }

//! Runs every check of a chain; calls fail(problem, index) for the first one that fails.
template <typename Fail>
bool check_chain(const Chain& c, Fail&& fail) {
  if (c.joint_count < 2 || c.joint_count > kMaxChainJoints) return fail(ChainProblem::JointCount, 0);
  for (std::size_t i = 0; i + 1 < c.joint_count; ++i) {
    if (!std::isfinite(c.lengths[i]) || c.lengths[i] <= 0.0) return fail(ChainProblem::Length, i);
    const JointLimit& l = c.limits[i];
    if (l.active) {
      for (double a : {l.up_deg, l.down_deg, l.left_deg, l.right_deg}) {
        if (!angle_ok(a, 0.0, 180.0)) return fail(ChainProblem::LimitAngle, i);
      }
      if (!angle_ok(l.hinge_min_deg, -180.0, 180.0) ||
          !angle_ok(l.hinge_max_deg, l.hinge_min_deg, 180.0)) {
        return fail(ChainProblem::HingeRange, i);
      }
    }
    if (c.has_rest) {
      const double n = c.rest_directions[i].norm();
      if (!std::isfinite(n) || n < 1e-9) return fail(ChainProblem::RestDirection, i);
    }
  }
  return true;
}

}  // namespace

double Chain::reach() const noexcept {
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < joint_count; ++i) sum += lengths[i];
  return sum;
}

bool Chain::valid() const noexcept {
  return check_chain(*this, [](ChainProblem, std::size_t) noexcept { return false; });
}

void Chain::validate() const {
  check_chain(*this, [this](ChainProblem p, std::size_t i) -> bool {
    const std::string who = "chain '" + name + "': ";
    const std::string idx = std::to_string(i);
    const JointLimit& l = limits[i];
    switch (p) {
      case ChainProblem::JointCount:
        throw std::invalid_argument(who + "needs 2.." + std::to_string(kMaxChainJoints) +
                                    " joints, has " + std::to_string(joint_count));
      case ChainProblem::Length:
        throw std::invalid_argument(who + "segment " + idx + " has length " +
                                    std::to_string(lengths[i]) +
                                    " m; lengths must be positive and finite");
      case ChainProblem::LimitAngle:
        throw std::invalid_argument(
            who + "limit of joint " + idx + " (up " + std::to_string(l.up_deg) + ", down " +
            std::to_string(l.down_deg) + ", left " + std::to_string(l.left_deg) + ", right " +
            std::to_string(l.right_deg) + "); angles must be within [0, 180] degrees");
      case ChainProblem::HingeRange:
        throw std::invalid_argument(who + "hinge range of joint " + idx + " is [" +
                                    std::to_string(l.hinge_min_deg) + ", " +
                                    std::to_string(l.hinge_max_deg) +
                                    "] degrees; need -180 <= min <= max <= 180");
      case ChainProblem::RestDirection:
        throw std::invalid_argument(who + "rest direction of segment " + idx +
                                    " is zero or not finite");
    }
    return false;
  });
}

}  // namespace legik
