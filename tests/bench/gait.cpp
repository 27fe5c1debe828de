#include "tests/bench/gait.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "solver/forward_kinematics.hpp"

namespace legik::bench {

Gait make_gait(const Chain& chain, int frame_count) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  constexpr double kRate = 120.0;
  Gait g;
  g.frames.resize(static_cast<std::size_t>(frame_count));
  for (int f = 0; f < frame_count; ++f) {
    const double t = f / kRate;
    const Vec3 pelvis(0.0, 1.2 * t, 0.95 + 0.02 * std::sin(4.0 * std::numbers::pi * t));
    for (int leg = 0; leg < 2; ++leg) {
      const double phase = 2.0 * std::numbers::pi * t + leg * std::numbers::pi;
      JointArray<Vec2> swings;
      swings.fill(Vec2::Zero());
      swings[0] = Vec2((leg == 0 ? -3.0 : 3.0) * kDeg, 25.0 * kDeg * std::sin(phase));
      swings[1] = Vec2(0.0, -(5.0 + 27.5 * (1.0 - std::cos(phase + 0.6))) * kDeg);
      swings[2] = Vec2(0.0, (90.0 + 12.0 * std::sin(phase - 0.8)) * kDeg);
      ChainTargets& tg = g.frames[static_cast<std::size_t>(f)][static_cast<std::size_t>(leg)];
      tg.root = pelvis + Vec3(leg == 0 ? -0.09 : 0.09, 0.0, 0.0);
      JointArray<Vec3> truth;
      forward_kinematics(chain, tg.root, tg.frame, swings, truth);
      tg.tip = truth[chain.joint_count - 1];
      tg.observed = truth;
    }
  }
  return g;
}

}  // namespace legik::bench
