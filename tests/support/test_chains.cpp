#include "tests/support/test_chains.hpp"

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>

namespace legik::test {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

JointLimit hinge(double min_deg, double max_deg) {
  JointLimit l;
  l.active = true;
  l.hinge_min_deg = min_deg;
  l.hinge_max_deg = max_deg;
  return l;
}

Vec2 uniform_direction_swing(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> phi(-std::numbers::pi, std::numbers::pi);
  const double theta = std::acos(u(rng));
  const double a = phi(rng);
  return {theta * std::cos(a), theta * std::sin(a)};
}

Vec2 swing_inside_cone(const JointLimit& l, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> phi(-std::numbers::pi, std::numbers::pi);
  const double r = std::sqrt(unit(rng)) * 0.999;
  const double a = phi(rng);
  const double x = r * std::cos(a);
  const double y = r * std::sin(a);
  return {x * (x >= 0 ? l.right_deg : l.left_deg) * kDeg, y * (y >= 0 ? l.up_deg : l.down_deg) * kDeg};
}

}  // namespace

JointLimit cone(double up, double down, double left, double right) {
  JointLimit l;
  l.active = true;
  l.up_deg = up;
  l.down_deg = down;
  l.left_deg = left;
  l.right_deg = right;
  return l;
}

Chain thesis_chain(bool constrained) {
  Chain c;
  c.name = constrained ? "thesis_constrained" : "thesis";
  c.joint_count = 4;
  c.lengths = {0.54, 0.477, 0.241};
  if (constrained) {
    c.kinds[1] = JointKind::Hinge;
    c.limits[0] = cone(100, 30, 40, 30);
    c.limits[1] = hinge(0, 150);
    c.limits[2] = cone(130, 20, 35, 25);
  }
  return c;
}

Chain hip_knee_ankle_chain(bool constrained) {
  Chain c;
  c.name = constrained ? "hka_constrained" : "hka";
  c.joint_count = 3;
  c.lengths = {0.43, 0.42};
  if (constrained) {
    c.kinds[1] = JointKind::Hinge;
    c.limits[0] = cone(100, 30, 40, 30);
    c.limits[1] = hinge(0, 150);
  }
  return c;
}

JointArray<Vec2> random_swings(const Chain& chain, std::mt19937_64& rng) {
  JointArray<Vec2> s;
  s.fill(Vec2::Zero());
  for (std::size_t i = 0; i + 1 < chain.joint_count; ++i) {
    const JointLimit& l = chain.limits[i];
    if (chain.kinds[i] == JointKind::Hinge) {
      const double lo = l.active ? l.hinge_min_deg : 0.0;
      const double hi = l.active ? l.hinge_max_deg : 180.0;
      std::uniform_real_distribution<double> psi(lo * kDeg, hi * kDeg);
      s[i] = Vec2(0.0, -psi(rng));
    } else {
      s[i] = l.active ? swing_inside_cone(l, rng) : uniform_direction_swing(rng);
    }
  }
  return s;
}

Mat3 random_yaw(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> a(-std::numbers::pi, std::numbers::pi);
  return Eigen::AngleAxisd(a(rng), Vec3::UnitZ()).toRotationMatrix();
}

int property_count(int fallback) {
  const char* v = std::getenv("LEGIK_PROPERTY_COUNT");
  if (v == nullptr || *v == '\0') return fallback;
  const int n = std::atoi(v);
  return n > 0 ? n : fallback;
}

}  // namespace legik::test
