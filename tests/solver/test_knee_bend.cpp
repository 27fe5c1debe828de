// The tracked model's knee-bend helpers: extended reach, quantile, the bend laws and regression,
// the offset regression, the residual kernel and the ankle hinge.
#include "solver/knee_bend.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <span>
#include <stdexcept>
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

//! `lo` and `hi` are the per-component minimum and maximum of `values` (a fit's clamp range).
template <typename V>
void expect_clamp_range(const V& lo, const V& hi, const std::vector<V>& values) {
  for (Eigen::Index c = 0; c < lo.size(); ++c) {
    double min = 1.0, max = -1.0;
    for (const V& v : values) {
      min = std::min(min, v(c));
      max = std::max(max, v(c));
    }
    EXPECT_DOUBLE_EQ(lo(c), min) << c;
    EXPECT_DOUBLE_EQ(hi(c), max) << c;
  }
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

// Random orientations, a hip-ankle direction pointing down and a flexion measure in [0.1, 0.3].
BendSample random_bend_sample(std::mt19937& rng, std::uniform_real_distribution<double>& uni) {
  BendSample s;
  s.pelvis = random_rotation(rng);
  s.foot = random_rotation(rng);
  s.axis = Vec3(uni(rng), uni(rng), -1.0).normalized();
  s.flex = 0.1 + 0.2 * (uni(rng) + 0.5);
  return s;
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
    BendSample s = random_bend_sample(rng, uni);
    s.direction = exact.predict(s.pelvis, s.foot, s.axis, s.flex);
    samples.push_back(s);
  }
  const BendRegression fit = fit_bend_regression(samples, 1e-9);
  EXPECT_LT((fit.weights - truth).cwiseAbs().maxCoeff(), 1e-4);
  // A strong ridge shrinks every weight but the constant toward zero.
  const BendRegression damped = fit_bend_regression(samples, 1e3);
  EXPECT_LT(damped.weights.rightCols<kBendFeatures - 1>().norm(), 0.05 * truth.norm());
}

TEST(KneeBend, OffsetRegressionRecoversAnAffineMapAndClampsToTheFittedRange) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-0.5, 0.5);
  OffsetRegression exact;
  for (int i = 0; i < exact.weights.size(); ++i) exact.weights.data()[i] = 0.02 * uni(rng);
  exact.lo = Vec2::Constant(-1.0);
  exact.hi = Vec2::Constant(1.0);
  std::vector<BendSample> samples;
  std::vector<Vec2> offsets;
  for (int i = 0; i < 200; ++i) {
    BendSample s = random_bend_sample(rng, uni);
    samples.push_back(s);
    offsets.push_back(exact.predict(s.pelvis, s.foot, s.axis, s.flex));
  }
  const OffsetRegression fit = fit_offset_regression(samples, offsets, 1e-12);
  EXPECT_LT((fit.weights - exact.weights).cwiseAbs().maxCoeff(), 1e-6);
  expect_clamp_range(fit.lo, fit.hi, offsets);
  // Far outside the fitted poses (a flexion 10x the window's) the offset stays in that range.
  const BendSample& s = samples.front();
  const Vec2 far = fit.predict(s.pelvis, s.foot, s.axis, 3.0);
  EXPECT_TRUE((far.array() >= fit.lo.array()).all() && (far.array() <= fit.hi.array()).all());
  EXPECT_THROW((void)fit_offset_regression(samples, std::span(offsets).first(10), 0.0),
               std::invalid_argument);
}

TEST(KneeBend, ResidualKernelFollowsASmoothResidualNearTheWindowAndFadesFarFromIt) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> uni(-0.5, 0.5);
  // A residual that is not affine in the features: a bump in the flexion measure and a product
  // of two pelvis-frame direction components.
  auto truth = [](const BendSample& s) {
    const Vec3 v = s.pelvis.transpose() * s.axis;
    return Vec3(0.3 * std::sin(20.0 * s.flex), 0.01 * v.x() * v.y() * 10.0, -0.005 * std::cos(15.0 * s.flex));
  };
  std::vector<BendSample> samples;
  std::vector<Vec3> residuals;
  static_assert(kMaxKernelSamples >= 200, "the samples below must all become centres");
  for (int i = 0; i < 200; ++i) {
    BendSample s = random_bend_sample(rng, uni);
    samples.push_back(s);
    residuals.push_back(truth(s));
  }
  const ResidualKernel k = fit_residual_kernel(samples, residuals, 0.63, 1e-3);
  ASSERT_FALSE(k.empty());
  EXPECT_EQ(k.centres.cols(), 200);
  // New poses inside the window's range: the kernel recovers most of the residual.
  double err = 0.0, base = 0.0;
  for (int i = 0; i < 100; ++i) {
    const BendSample s = random_bend_sample(rng, uni);
    err += (k.predict(s.pelvis, s.axis, s.flex) - truth(s)).cwiseAbs().x();
    base += truth(s).cwiseAbs().x();
  }
  EXPECT_LT(err, 0.1 * base) << err / base;  // measured 0.04
  // Clamped to the fitted residuals' range, and zero far from every window pose.
  expect_clamp_range(k.lo, k.hi, residuals);
  // The per-frame sum runs in single precision (packed, SIMD): at each window pose it agrees with
  // the same sum in double precision over the fitted centres and weights.
  for (int j = 0; j < 200; j += 37) {
    Vec3 ref = Vec3::Zero();
    for (Eigen::Index i = 0; i < k.centres.cols(); ++i) {
      ref += std::exp(-k.gamma * (k.centres.col(i) - k.centres.col(j)).squaredNorm()) * k.weights.col(i);
    }
    ref = ref.cwiseMax(k.lo).cwiseMin(k.hi);
    const Vec3 got = k.predict(samples[j].pelvis, samples[j].axis, samples[j].flex);
    EXPECT_LT((got - ref).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + ref.cwiseAbs().maxCoeff())) << j;
  }
  const BendSample& s = samples.front();
  EXPECT_LT(k.predict(s.pelvis, s.axis, 5.0).norm(), 1e-9);
  // Off (width 0), too few samples, mismatched sizes; a long window is thinned.
  EXPECT_TRUE(fit_residual_kernel(samples, residuals, 0.0, 1.0).empty());
  EXPECT_TRUE(fit_residual_kernel(std::span(samples).first(5), std::span(residuals).first(5), 0.63, 1.0).empty());
  EXPECT_EQ(fit_residual_kernel(samples, residuals, 0.0, 1.0).predict(s.pelvis, s.axis, s.flex), Vec3::Zero());
  EXPECT_THROW((void)fit_residual_kernel(samples, std::span(residuals).first(10), 0.63, 1.0),
               std::invalid_argument);
  std::vector<BendSample> many;
  std::vector<Vec3> many_residuals;
  for (std::size_t i = 0; i < 2 * kMaxKernelSamples + 7; ++i) {
    many.push_back(samples[i % samples.size()]);
    many_residuals.push_back(residuals[i % samples.size()]);
  }
  EXPECT_EQ(fit_residual_kernel(many, many_residuals, 0.63, 1.0).centres.cols(),
            static_cast<Eigen::Index>(kMaxKernelSamples));
}

// Each output takes its own ridge (the tracked model regularises the bend angle's residual less
// than the offsets'): output o of a fit with ridges (r0, r1, r2) is output o of the fit with r_o
// for all three, and a smaller ridge fits the window's residuals more closely.
TEST(KneeBend, ResidualKernelTakesARidgePerOutput) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> uni(-0.5, 0.5);
  std::vector<BendSample> samples;
  std::vector<Vec3> residuals;
  for (int i = 0; i < 120; ++i) {
    const BendSample s = random_bend_sample(rng, uni);
    samples.push_back(s);
    residuals.emplace_back(0.3 * std::sin(20.0 * s.flex) + 0.05 * uni(rng), 0.01 * uni(rng),
                           -0.005 * std::cos(15.0 * s.flex));
  }
  const ResidualKernel mixed = fit_residual_kernel(samples, residuals, 0.63, Vec3(0.1, 1.0, 3.0));
  const ResidualKernel r01 = fit_residual_kernel(samples, residuals, 0.63, 0.1);
  const ResidualKernel r1 = fit_residual_kernel(samples, residuals, 0.63, 1.0);
  const ResidualKernel r3 = fit_residual_kernel(samples, residuals, 0.63, 3.0);
  ASSERT_FALSE(mixed.empty());
  EXPECT_LT((mixed.weights.row(0) - r01.weights.row(0)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((mixed.weights.row(1) - r1.weights.row(1)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((mixed.weights.row(2) - r3.weights.row(2)).cwiseAbs().maxCoeff(), 1e-12);
  // The packed single-precision copy is what predict() sums: it carries the per-output weights.
  double fit01 = 0.0, fit1 = 0.0;
  for (std::size_t j = 0; j < samples.size(); ++j) {
    const BendSample& s = samples[j];
    const Vec3 a = mixed.predict(s.pelvis, s.axis, s.flex);
    const Vec3 b = r1.predict(s.pelvis, s.axis, s.flex);
    EXPECT_LT(std::abs(a.y() - b.y()), 1e-6) << j;
    fit01 += std::abs(a.x() - residuals[j].x());
    fit1 += std::abs(b.x() - residuals[j].x());
  }
  EXPECT_LT(fit01, 0.8 * fit1) << fit01 / fit1;
}

TEST(KneeBend, ApexOffsetIsZeroAtTheTriangleApexAndMeasuresAlongAndAway) {
  const Chain c = two_segments(0.4, 0.38);
  const Vec3 hip(0.1, 0.2, 1.0);
  const Vec3 u = Vec3(0.1, 0.2, -1.0).normalized();
  const Vec3 away = u.cross(Vec3::UnitX()).normalized();
  const double d = 0.7;
  const double a = (0.4 * 0.4 - 0.38 * 0.38 + d * d) / (2.0 * d);
  const Vec3 apex = hip + a * u + std::sqrt(0.4 * 0.4 - a * a) * away;
  EXPECT_LT(apex_offset(c, hip, u, d, apex).norm(), 1e-12);
  const Vec2 off = apex_offset(c, hip, u, d, apex + 0.01 * u - 0.02 * away);
  EXPECT_NEAR(off.x(), 0.01, 1e-12);
  EXPECT_NEAR(off.y(), -0.02, 1e-12);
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

//! A synthetic ankle hinge: in the foot frame the shank swings in the plane through the ankle
//! normal to `axis`, the thigh in a plane tilted off it by up to `tilt` (the hip off that plane).
struct HingeLeg {
  std::vector<Mat3> foot;
  std::vector<Vec3> knee;  //!< foot frame, from the ankle centre
  std::vector<Vec3> hip;   //!< foot frame, from the ankle centre
};
HingeLeg hinge_leg(const Vec3& axis, double tilt, std::mt19937& rng) {
  std::uniform_real_distribution<double> shank(0.1, 0.6), knee_bend(0.05, 1.2), off(-tilt, tilt);
  const Vec3 b = axis.unitOrthogonal();
  const Vec3 c = axis.cross(b);
  HingeLeg leg;
  for (int i = 0; i < 200; ++i) {
    const double t = shank(rng);
    const Vec3 knee = 0.4 * (std::cos(t) * b + std::sin(t) * c);
    const double th = t + knee_bend(rng);
    leg.knee.push_back(knee);
    leg.hip.push_back(knee + 0.42 * (std::cos(th) * b + std::sin(th) * c) + off(rng) * axis);
    leg.foot.push_back(random_rotation(rng));
  }
  return leg;
}

//! In the world: each sample's knee about its hip-ankle line, seen from a reference turned off
//! the true bend direction (either way), is recovered from `hinge`'s plane alone.
void expect_bend_recovered(const AnkleHinge& hinge, const HingeLeg& leg) {
  const Vec3 ankle(0.3, -0.1, 0.08);
  for (std::size_t i = 0; i < leg.knee.size(); ++i) {
    const Vec3 hip = ankle + leg.foot[i] * leg.hip[i];
    const Vec3 knee = ankle + leg.foot[i] * leg.knee[i];
    const double dist = (ankle - hip).norm();
    const Vec3 u = (ankle - hip) / dist;
    const double along = (knee - hip).dot(u);
    const Vec3 perp = (knee - hip) - along * u;
    const Vec3 truth = perp.normalized();
    for (double turn : {-0.1, 0.1}) {
      const Vec3 ref = std::cos(turn) * truth + std::sin(turn) * u.cross(truth);
      const double phi = hinge.bend_angle(leg.foot[i], u, dist, along, perp.norm(), ref);
      EXPECT_NEAR(phi, -turn, 1e-8) << i;
    }
  }
}

TEST(KneeBend, AnkleHingeFitRecoversThePlaneAndTheBendDirection) {
  std::mt19937 rng(12);
  const Vec3 axis = Vec3(0.1, 1.0, 0.05).normalized();
  const HingeLeg leg = hinge_leg(axis, 0.05, rng);
  const AnkleHinge hinge = fit_ankle_hinge(leg.knee, leg.hip, 1e-9);
  ASSERT_FALSE(hinge.empty());
  EXPECT_NEAR(std::abs(hinge.normal.dot(axis)), 1.0, 1e-12);
  EXPECT_LT(hinge.offset.norm(), 1e-9);  // the plane passes through the ankle, whatever the hip
  expect_bend_recovered(hinge, leg);
}

TEST(KneeBend, AnkleHingeOffsetFollowsTheHipAndMissesGiveTheClosestApproach) {
  std::mt19937 rng(5);
  const Vec3 axis = Vec3(0.0, 1.0, 0.1).normalized();
  HingeLeg leg = hinge_leg(axis, 0.05, rng);
  // Each sample gets a twin turned by 180 degrees about the axis (so the plane's normal is not
  // pulled off the axis), then the knee leaves the plane by 4 mm plus a quarter of the hip's
  // distance from it (the leg tilting over the foot).
  const std::size_t n = leg.knee.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Mat3 turn = Eigen::AngleAxisd(std::numbers::pi, axis).toRotationMatrix();
    leg.knee.push_back(turn * leg.knee[i]);
    leg.hip.push_back(turn * leg.hip[i]);
    leg.foot.push_back(leg.foot[i]);
  }
  for (std::size_t i = 0; i < leg.knee.size(); ++i) {
    leg.knee[i] += (0.004 + 0.25 * leg.hip[i].dot(axis)) * axis;
  }
  const AnkleHinge hinge = fit_ankle_hinge(leg.knee, leg.hip, 1e-12);
  const double sign = hinge.normal.dot(axis);  // the plane is the same with either normal
  ASSERT_NEAR(std::abs(sign), 1.0, 1e-9);
  EXPECT_NEAR(sign * hinge.offset(0), 0.004, 1e-9);
  EXPECT_LT((sign * hinge.offset.tail<3>() - 0.25 * axis).norm(), 1e-8);
  expect_bend_recovered(hinge, leg);
  // Held at the constant, the plane misses the knees by about the tilt (a 4 mm ridge still
  // recovers most of it: the ridge is per sample on metre-scale hip coordinates).
  const AnkleHinge flat = fit_ankle_hinge(leg.knee, leg.hip, 1e6);
  EXPECT_LT(flat.offset.tail<3>().norm(), 1e-6);
  EXPECT_GT(std::abs(fit_ankle_hinge(leg.knee, leg.hip, 1e-4).offset.tail<3>().dot(axis)), 0.2);
  // A plane that misses the knee's circle: the point of the circle nearest it.
  AnkleHinge far;
  far.normal = Vec3::UnitX();
  far.offset(0) = 1.0;
  const Vec3 u = -Vec3::UnitZ();
  const Vec3 ref = Vec3(0.0, 1.0, 0.0);
  const double phi = far.bend_angle(Mat3::Identity(), u, 0.8, 0.4, 0.05, ref);
  const Vec3 dir = std::cos(phi) * ref + std::sin(phi) * u.cross(ref);
  EXPECT_NEAR(dir.x(), 1.0, 1e-12);
  EXPECT_EQ(AnkleHinge{}.bend_angle(Mat3::Identity(), u, 0.8, 0.4, 0.05, ref), 0.0);
  const std::span<const Vec3> knee(leg.knee), hip(leg.hip);
  EXPECT_THROW((void)fit_ankle_hinge(knee, hip.first(3), 1e-4), std::invalid_argument);
  EXPECT_TRUE(fit_ankle_hinge(knee.first(9), hip.first(9), 1e-4).empty());
}

TEST(KneeBend, ExtensionWeightIsASmoothstepOverTheSpanFromTheStraightestLeg) {
  EXPECT_EQ(extension_weight(0.10, 0.10, 0.30, 0.2), 0.0);   // the straightest window leg
  EXPECT_EQ(extension_weight(0.05, 0.10, 0.30, 0.2), 0.0);   // straighter still
  EXPECT_EQ(extension_weight(0.14, 0.10, 0.30, 0.2), 1.0);   // lo + 0.2 (hi - lo) and beyond
  EXPECT_EQ(extension_weight(0.30, 0.10, 0.30, 0.2), 1.0);
  EXPECT_NEAR(extension_weight(0.12, 0.10, 0.30, 0.2), 0.5, 1e-12);  // halfway
  EXPECT_NEAR(extension_weight(0.11, 0.10, 0.30, 0.2), 0.15625, 1e-12);
  EXPECT_EQ(extension_weight(0.10, 0.20, 0.20, 0.2), 1.0);   // no range: no blend
  EXPECT_EQ(extension_weight(0.10, 0.10, 0.30, 0.0), 1.0);
}

// The foot-frame knee map: near extension the knee marker's offset from the ankle centre is an
// affine map of the hip's (foot frame); away from extension it is not (a bent knee), and the fit
// weights the near-extension samples so that the map holds there.
TEST(KneeBend, FootKneeMapRecoversTheAffineMapOfTheNearExtensionSamples) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-0.05, 0.05);
  Eigen::Matrix<double, 3, 4> truth;
  truth << 0.02, 0.5, 0.01, -0.02,  //
      -0.03, 0.02, 0.45, 0.0,       //
      0.01, -0.01, 0.03, 0.55;
  std::vector<Vec3> knee, hip;
  std::vector<double> flex;
  for (int i = 0; i < 200; ++i) {
    const Vec3 q = Vec3(0.05, 0.1, 0.8) + Vec3(uni(rng), uni(rng), uni(rng));
    const double f = 0.05 + 0.3 * (i % 20) / 19.0;
    Vec3 p = truth.col(0) + truth.rightCols<3>() * q;
    if (f > 0.11) p += Vec3(0.0, 2.0 * (f - 0.11), 0.3 * (f - 0.11)) + 0.02 * Vec3::UnitX() * uni(rng);
    knee.push_back(p);
    hip.push_back(q);
    flex.push_back(f);
  }
  // Near extension (flex within 0.2 of the range from its low end, 0.05-0.11) the map is exact.
  const FootKneeMap map = fit_foot_knee_map(knee, hip, flex, 0.2, 0.0, 1e-12);
  ASSERT_FALSE(map.empty());
  EXPECT_LT((map.weights - truth).norm(), 1e-6);
  for (std::size_t i = 0; i < knee.size(); ++i) {
    if (flex[i] <= 0.11) {
      EXPECT_LT((map.predict(hip[i]) - knee[i]).norm(), 1e-7) << i;
    }
  }
  // Weighting every sample alike (a span of the whole range and more, a floor) misses it.
  const FootKneeMap flat = fit_foot_knee_map(knee, hip, flex, 1e-9, 1.0, 1e-12);
  ASSERT_FALSE(flat.empty());
  EXPECT_GT((flat.predict(hip[0]) - knee[0]).norm(), 1e-3);
  EXPECT_TRUE(fit_foot_knee_map(std::span(knee).first(9), std::span(hip).first(9),
                                std::span(flex).first(9), 0.2, 0.05, 1e-4).empty());
  EXPECT_TRUE(fit_foot_knee_map(knee, hip, flex, 0.0, 0.05, 1e-4).empty());
  EXPECT_EQ(FootKneeMap{}.predict(Vec3::Ones()), Vec3::Zero());
  EXPECT_THROW((void)fit_foot_knee_map(knee, std::span(hip).first(10), flex, 0.2, 0.05, 1e-4),
               std::invalid_argument);
}

}  // namespace
}  // namespace legik
