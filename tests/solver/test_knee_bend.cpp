// The tracked model's knee-bend helpers: extended reach, quantile, the bend laws and regression.
#include "solver/knee_bend.hpp"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace legik {
namespace {

Chain two_segments(double l1, double l2) {
  Chain c;
  c.joint_count = 3;
  c.lengths[0] = l1;
  c.lengths[1] = l2;
  return c;
}

Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

TEST(KneeBend, ExtendedReachKeepsTheMarkerOffTheLine) {
  const Chain c = two_segments(0.4, 0.38);
  EXPECT_DOUBLE_EQ(extended_reach(c, 0.0), 0.78);
  const double r = 0.05;
  const double reach = extended_reach(c, r);
  EXPECT_LT(reach, 0.78);
  // The apex of the triangle with sides l1, l2 and base `reach` is exactly r off the base.
  const double a = (0.4 * 0.4 - 0.38 * 0.38 + reach * reach) / (2.0 * reach);
  EXPECT_NEAR(std::sqrt(0.4 * 0.4 - a * a), r, 1e-12);
  EXPECT_DOUBLE_EQ(flexion_measure(c, 0.80), 0.0);  // over-extended: no flexion, no NaN
  EXPECT_NEAR(flexion_measure(c, 0.74), 0.2, 1e-12);
}

TEST(KneeBend, QuantileIsNearestRankAndNaNWhenEmpty) {
  const std::vector<double> v = {5.0, 1.0, 4.0, 2.0, 3.0};
  EXPECT_EQ(quantile(v, 0.0), 1.0);
  EXPECT_EQ(quantile(v, 0.5), 3.0);
  EXPECT_EQ(quantile(v, 1.0), 5.0);
  EXPECT_EQ(quantile(v, 2.0), 5.0);  // clamped
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
}

TEST(KneeBend, RegressionRecoversAnAffineBendMap) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-0.5, 0.5);
  Eigen::Matrix<double, 3, kBendFeatures> truth;
  for (int i = 0; i < truth.size(); ++i) truth.data()[i] = uni(rng);
  BendRegression exact;
  exact.weights = truth;
  std::vector<BendSample> samples;
  for (int i = 0; i < 200; ++i) {
    BendSample s;
    s.pelvis = random_rotation(rng);
    s.foot = random_rotation(rng);
    s.axis = Vec3(uni(rng), uni(rng), -1.0).normalized();
    s.flex = 0.1 + 0.2 * (uni(rng) + 0.5);
    s.direction = exact.predict(s.pelvis, s.foot, s.axis, s.flex);
    samples.push_back(s);
  }
  const BendRegression fit = fit_bend_regression(samples, 1e-9);
  EXPECT_LT((fit.weights - truth).cwiseAbs().maxCoeff(), 1e-4);
  // A strong ridge shrinks every weight but the constant toward zero.
  const BendRegression damped = fit_bend_regression(samples, 1e3);
  EXPECT_LT(damped.weights.rightCols<kBendFeatures - 1>().norm(), 0.05 * truth.norm());
}

TEST(KneeBend, AngleLawFollowsAFlexionDependentTurn) {
  // The marker turns about the hip-ankle line by phi = 0.3 + 2 flex against the foot's x axis.
  std::mt19937 rng(3);
  std::vector<BendSample> samples;
  for (int i = 0; i < 100; ++i) {
    BendSample s;
    s.pelvis = Mat3::Identity();
    s.foot = Eigen::AngleAxisd(0.2 * i / 100.0, Vec3::UnitZ()).toRotationMatrix();
    s.axis = -Vec3::UnitZ();
    s.flex = 0.3 * i / 100.0;
    const Vec3 ea = s.foot.col(0);
    const Vec3 eb = s.axis.cross(ea);
    const double phi = 0.3 + 2.0 * s.flex;
    s.direction = std::cos(phi) * ea + std::sin(phi) * eb;
    samples.push_back(s);
  }
  const BendLaw law = fit_bend_law(samples, true);
  for (const BendSample& s : samples) {
    EXPECT_LT((law.predict(s.foot, s.axis, s.flex) - s.direction).norm(), 1e-3);
  }
}

}  // namespace
}  // namespace legik
