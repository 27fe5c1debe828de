#include "solver/chain.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace legik {

double Chain::reach() const noexcept {
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < joint_count; ++i) sum += lengths[i];
  return sum;
}

void Chain::validate() const {
  const std::string who = "chain '" + name + "': ";
  if (joint_count < 2 || joint_count > kMaxChainJoints) {
    throw std::invalid_argument(who + "needs 2.." + std::to_string(kMaxChainJoints) +
                                " joints, has " + std::to_string(joint_count));
  }
  for (std::size_t i = 0; i + 1 < joint_count; ++i) {
    if (!std::isfinite(lengths[i]) || lengths[i] <= 0.0) {
      throw std::invalid_argument(who + "segment " + std::to_string(i) +
                                  " has length " + std::to_string(lengths[i]) +
                                  " m; lengths must be positive and finite");
    }
  }
  for (std::size_t i = 0; i < joint_count; ++i) {
    const JointLimit& l = limits[i];
    if (!l.active) continue;
    for (double a : {l.up_deg, l.down_deg, l.left_deg, l.right_deg}) {
      if (!std::isfinite(a) || a < 0.0 || a > 180.0) {
        throw std::invalid_argument(who + "limit of joint " + std::to_string(i) +
                                    " has angle " + std::to_string(a) +
                                    "; angles must be within [0, 180] degrees");
      }
    }
  }
}

}  // namespace legik
