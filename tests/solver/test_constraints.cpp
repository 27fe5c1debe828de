#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "solver/constraints.hpp"
#include "tests/support/test_chains.hpp"

namespace legik {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(Constraints, SwingBasisIsOrthonormalEvenAlongTheLateralAxis) {
  const Mat3 frame(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  for (const Vec3& r : {Vec3(-frame.col(2)), Vec3(frame.col(0)), Vec3(-frame.col(0)),
                        Vec3(Vec3(1, 2, 3).normalized())}) {
    const SwingBasis b = swing_basis(r, frame);
    EXPECT_NEAR(b.right.norm(), 1.0, 1e-12);
    EXPECT_NEAR(b.up.norm(), 1.0, 1e-12);
    EXPECT_NEAR(b.right.dot(r), 0.0, 1e-12);
    EXPECT_NEAR(b.up.dot(r), 0.0, 1e-12);
    EXPECT_NEAR(b.right.dot(b.up), 0.0, 1e-12);
  }
  // Hanging down: right is the lateral axis, up is forward.
  const SwingBasis down = swing_basis(-frame.col(2), frame);
  EXPECT_LT((down.right - frame.col(0)).norm(), 1e-12);
  EXPECT_LT((down.up - frame.col(1)).norm(), 1e-12);
}

TEST(Constraints, SwingRoundTripsBeyondNinetyDegrees) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Mat3 frame = Mat3::Identity();
  const Vec3 r = -Vec3::UnitZ();
  const SwingBasis b = swing_basis(r, frame);
  for (int k = 0; k < 1000; ++k) {
    const Vec3 d = Vec3(u(rng), u(rng), u(rng)).normalized();
    const Vec2 s = swing_of(d, r, b);
    EXPECT_NEAR(s.norm(), std::acos(std::clamp(d.dot(r), -1.0, 1.0)), 1e-9);
    EXPECT_LT((direction_from_swing(s, r, b) - d).norm(), 1e-9);
  }
}

TEST(Constraints, ConeKeepsInsideAndClampsEachQuadrantToTheNearestEllipsePoint) {
  const JointLimit l = test::cone(20, 40, 60, 100);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < 600; ++k) {
    const Vec2 s(u(rng), u(rng));
    const double a = (s.x() >= 0 ? l.right_deg : l.left_deg) * kDeg;
    const double b = (s.y() >= 0 ? l.up_deg : l.down_deg) * kDeg;
    const double q = std::hypot(s.x() / a, s.y() / b);
    const Vec2 c = clamp_swing_to_cone(s, l);
    if (q <= 1.0) {
      EXPECT_EQ(c, s);
      EXPECT_EQ(cone_violation(s, l), 0.0);
      continue;
    }
    EXPECT_NEAR(std::hypot(c.x() / a, c.y() / b), 1.0, 1e-9);
    EXPECT_GE(c.x() * s.x(), 0.0);
    EXPECT_GE(c.y() * s.y(), 0.0);
    // Nearest point of the quarter-ellipse, against a dense sampling of it.
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 20000; ++i) {
      const double t = 0.5 * std::numbers::pi * i / 20000.0;
      const Vec2 p(std::copysign(a * std::cos(t), s.x()), std::copysign(b * std::sin(t), s.y()));
      best = std::min(best, (p - s).norm());
    }
    EXPECT_LE((c - s).norm(), best + 1e-6);
    EXPECT_NEAR(cone_violation(s, l), (c - s).norm(), 1e-12);
  }
}

TEST(Constraints, CircularConeClampsRadially) {
  // The thesis's Table 2 cones are 10 degrees every way: the nearest point is the radial one.
  const JointLimit l = test::cone(10, 10, 10, 10);
  const double r = 10 * kDeg;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 400; ++k) {
    const Vec2 s(u(rng), u(rng));
    const Vec2 c = clamp_swing_to_cone(s, l);
    if (s.norm() <= r) {
      EXPECT_EQ(c, s);
      continue;
    }
    EXPECT_LT((c - s * (r / s.norm())).norm(), 1e-15);
    EXPECT_NEAR(cone_violation(s, l), s.norm() - r, 1e-15);
  }
}

TEST(Constraints, DefaultHingeRangeClampsToTheNearerBound) {
  // [0, pi] (an inactive limit on a hinge, and the thesis's knee) takes a path without atan2.
  const Mat3 frame = Mat3::Identity();
  const Vec3 r = -Vec3::UnitZ();
  const SwingBasis b = swing_basis(r, frame);
  const double pi = std::numbers::pi;
  for (double psi = -179.0; psi <= 180.0; psi += 7.0) {
    const Vec3 d = (std::cos(psi * kDeg) * r - std::sin(psi * kDeg) * b.up + 0.2 * b.right).normalized();
    const Vec3 p = project_hinge(d, r, b, 0.0, pi);
    const double bound = psi >= 0.0 ? psi * kDeg : (psi > -90.0 ? 0.0 : pi);
    EXPECT_LT((p - (std::cos(bound) * r - std::sin(bound) * b.up)).norm(), 1e-12) << psi;
  }
}

TEST(Constraints, OnLimitFindsConeEdgesAndHingeBounds) {
  Chain c = test::hip_knee_ankle_chain(false);
  const Mat3 frame = Mat3::Identity();
  const Vec3 down = -Vec3::UnitZ();
  const SwingBasis b0 = swing_basis(down, frame);
  // Unconstrained ball segment: never on a limit.
  EXPECT_FALSE(on_limit(c, 0, direction_from_swing(Vec2(0.0, 1.0), down, b0), down, frame, 1e-6));
  c.limits[0] = test::cone(20, 20, 20, 20);
  const Vec3 edge = direction_from_swing(Vec2(0.0, 20 * kDeg), down, b0);
  const Vec3 inside = direction_from_swing(Vec2(0.0, 19 * kDeg), down, b0);
  EXPECT_TRUE(on_limit(c, 0, edge, down, frame, 1e-6));
  EXPECT_FALSE(on_limit(c, 0, inside, down, frame, 1e-6));
  c.kinds[1] = JointKind::Hinge;
  c.limits[1].active = true;
  c.limits[1].hinge_min_deg = 0.0;
  c.limits[1].hinge_max_deg = 150.0;
  const Vec3 thigh = down;
  const SwingBasis b1 = swing_basis(thigh, frame);
  const auto flexed = [&](double deg) {
    return Vec3(std::cos(deg * kDeg) * thigh - std::sin(deg * kDeg) * b1.up);
  };
  EXPECT_TRUE(on_limit(c, 1, flexed(0.0), thigh, frame, 1e-6));
  EXPECT_TRUE(on_limit(c, 1, flexed(150.0), thigh, frame, 1e-6));
  EXPECT_FALSE(on_limit(c, 1, flexed(60.0), thigh, frame, 1e-6));
}

TEST(Constraints, ZeroAngleLimitsLeaveOnlyTheirAxis) {
  const JointLimit l = test::cone(30, 30, 0, 0);  // the thesis's knee-like "left 0 / right 0"
  EXPECT_LT((clamp_swing_to_cone(Vec2(0.2, 0.1), l) - Vec2(0.0, 0.1)).norm(), 1e-12);
  EXPECT_LT((clamp_swing_to_cone(Vec2(-0.2, 0.9), l) - Vec2(0.0, 30 * kDeg)).norm(), 1e-12);
  const JointLimit none = test::cone(0, 0, 0, 0);
  EXPECT_EQ(clamp_swing_to_cone(Vec2(0.3, -0.4), none), Vec2(0.0, 0.0));
}

TEST(Constraints, HingeProjectsIntoItsPlaneAndClampsWithWrap) {
  const Mat3 frame = Mat3::Identity();
  const Vec3 r = -Vec3::UnitZ();
  const SwingBasis b = swing_basis(r, frame);
  const double lo = 0.0;
  const double hi = 150 * kDeg;
  // Out of plane: projected, flexion kept.
  const Vec3 d = Vec3(0.3, -0.5, -0.8).normalized();
  const Vec3 p = project_hinge(d, r, b, lo, hi);
  EXPECT_NEAR(p.dot(b.right), 0.0, 1e-12);
  EXPECT_NEAR(hinge_angle(p, r, b), std::atan2(0.5, 0.8), 1e-12);
  // Bending the wrong way (knee apex backward): onto the nearer bound.
  EXPECT_NEAR(hinge_angle(project_hinge(Vec3(0, 0.2, -1).normalized(), r, b, lo, hi), r, b), 0.0,
              1e-12);
  // -170 degrees is 40 degrees from +150 across the +-180 wrap, 170 from 0: clamps to 150.
  const Vec3 wrapped = std::cos(-170 * kDeg) * r - std::sin(-170 * kDeg) * b.up;
  EXPECT_NEAR(hinge_angle(project_hinge(wrapped, r, b, lo, hi), r, b), hi, 1e-12);
}

TEST(Constraints, ChainHingeWithoutActiveLimitBendsForwardOnly) {
  Chain c = test::hip_knee_ankle_chain(false);
  c.kinds[1] = JointKind::Hinge;
  const Mat3 frame = Mat3::Identity();
  const Vec3 thigh = -Vec3::UnitZ();
  const Vec3 backward_apex = Vec3(0, 0.5, -1).normalized();  // shank forward: wrong side
  const Vec3 fixed = constrain_direction(c, 1, backward_apex, thigh, frame);
  EXPECT_NEAR(fixed.dot(thigh), 1.0, 1e-12);
  EXPECT_GT(constraint_violation(c, 1, backward_apex, thigh, frame), 0.4);
  const Vec3 good = Vec3(0, -0.5, -1).normalized();
  EXPECT_LT(constraint_violation(c, 1, good, thigh, frame), 1e-12);
}

TEST(ChainValidation, NamesTheBadField) {
  Chain c = test::thesis_chain(true);
  EXPECT_TRUE(c.valid());
  EXPECT_NO_THROW(c.validate());
  c.limits[1].hinge_min_deg = 90;
  c.limits[1].hinge_max_deg = 10;
  EXPECT_FALSE(c.valid());
  try {
    c.validate();
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hinge range of joint 1"), std::string::npos) << e.what();
  }
  c = test::thesis_chain(false);
  c.has_rest = true;
  c.rest_directions[0] = Vec3(0, 0, -1);
  c.rest_directions[1] = Vec3(0, 0, -1);
  EXPECT_FALSE(c.valid());  // segment 2's rest direction is zero
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace legik
