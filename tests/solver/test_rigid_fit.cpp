#include "solver/rigid_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "solver/pose_prior.hpp"

namespace legik {
namespace {

TEST(RigidFit, KabschRecoversAKnownTransform) {
  RigidTemplate t;
  t.count = 4;
  t.local[0] = Vec3(0.1, 0.0, 0.0);
  t.local[1] = Vec3(-0.1, 0.0, 0.0);
  t.local[2] = Vec3(0.0, 0.12, 0.02);
  t.local[3] = Vec3(0.0, -0.05, 0.1);
  const Mat3 r = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 tr(1.0, -2.0, 0.9);
  JointArray<Vec3> world;
  for (std::size_t i = 0; i < 4; ++i) world[i] = r * t.local[i] + tr;
  RigidPose pose;
  ASSERT_TRUE(fit_rigid(t, world, pose));
  EXPECT_LT((pose.rotation - r).norm(), 1e-12);
  EXPECT_LT((pose.translation - tr).norm(), 1e-12);
  world[3] = Vec3::Constant(std::nan(""));  // 3 of 4 visible is still a fit
  ASSERT_TRUE(fit_rigid(t, world, pose));
  EXPECT_LT((pose.rotation - r).norm(), 1e-9);
  world[2] = Vec3::Constant(std::nan(""));
  EXPECT_FALSE(fit_rigid(t, world, pose));
}

// The textbook Kabsch (JacobiSVD with the reflection guard), what fit_rigid computed before its
// closed-form path: the reference it must agree with.
Mat3 kabsch_svd(const RigidTemplate& t, const JointArray<Vec3>& world) {
  Vec3 lc = Vec3::Zero();
  Vec3 wc = Vec3::Zero();
  for (std::size_t i = 0; i < t.count; ++i) {
    lc += t.local[i];
    wc += world[i];
  }
  lc /= static_cast<double>(t.count);
  wc /= static_cast<double>(t.count);
  Mat3 h = Mat3::Zero();
  for (std::size_t i = 0; i < t.count; ++i) h += (t.local[i] - lc) * (world[i] - wc).transpose();
  const Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 d = Mat3::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixV() * d * svd.matrixU().transpose();
}

TEST(RigidFit, AgreesWithTheSvdOnNoisyClustersOfThreeToSixMarkers) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  double worst = 0.0;
  for (int trial = 0; trial < 3000; ++trial) {
    RigidTemplate t;
    t.count = 3 + static_cast<std::size_t>(trial % 4);
    const double flat = trial % 3 == 0 ? 0.0 : 1.0;            // coplanar clusters too
    const double thin = trial % 7 == 0 ? 0.01 : 1.0;           // long, narrow ones (s2 << s1)
    for (std::size_t i = 0; i < t.count; ++i) t.local[i] = 0.1 * Vec3(u(rng), thin * u(rng), flat * u(rng));
    const Mat3 r = Eigen::AngleAxisd(3.0 * u(rng), Vec3(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    const double sigma = trial % 5 == 0 ? 0.02 : 0.001;         // 1 mm, and 2 cm of skin motion
    JointArray<Vec3> world;
    for (std::size_t i = 0; i < t.count; ++i) {
      world[i] = r * t.local[i] + Vec3(0.5, 1.0, -0.2) + sigma * Vec3(noise(rng), noise(rng), noise(rng));
    }
    RigidPose pose;
    ASSERT_TRUE(fit_rigid(t, world, pose)) << trial;
    const Mat3 want = kabsch_svd(t, world);
    worst = std::max(worst, (pose.rotation - want).norm());
    EXPECT_LT((pose.rotation - want).norm(), 1e-9) << "trial " << trial << ", " << t.count << " markers";
    EXPECT_NEAR(pose.rotation.determinant(), 1.0, 1e-12) << trial;
  }
  std::printf("worst |R - R_svd| %.3g\n", worst);
}

TEST(RigidFit, SphereFitFindsTheCentreOfAnArcUpToThePrior) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.001);
  const Vec3 centre(0.1, 0.2, 1.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 200; ++i) {
    const double a = -0.6 + 1.2 * i / 199.0;   // flexion-like sweep
    const double b = 0.3 * std::sin(3.0 * a);  // some abduction
    pts.push_back(centre + 0.4 * Vec3(std::sin(a) * std::cos(b), std::sin(b), -std::cos(a) * std::cos(b)) +
                  Vec3(noise(rng), noise(rng), noise(rng)));
  }
  const SphereFit fit = fit_sphere(pts, centre + Vec3(0.02, -0.02, 0.02), 0.03);
  EXPECT_LT((fit.centre - centre).norm(), 0.005);
  EXPECT_NEAR(fit.radius, 0.4, 0.005);
  EXPECT_LT(fit.rms_residual, 0.002);
  EXPECT_THROW((void)fit_sphere(std::vector<Vec3>(3, centre), centre, 0.03), std::invalid_argument);
}

TEST(RigidFit, PinToExcitationTakesTheGuessOnlyAlongDirectionsNotSwept) {
  const Vec3 centre(0.1, 0.2, 1.0);
  const Vec3 guess = centre + Vec3(0.03, -0.02, 0.04);
  // A flexion sweep (about x, ~0.3 rad spread) with an abduction (about y, ~0.1 rad) sweeps every
  // direction, the one along the thigh (the radius) too, beyond theta: the fit is kept.
  std::vector<Vec3> wide, arc;
  for (int i = 0; i < 200; ++i) {
    const double a = -0.5 + 1.0 * i / 199.0;
    const double b = 0.15 * std::sin(5.0 * a);
    wide.push_back(centre + 0.4 * Vec3(std::sin(b), std::sin(a) * std::cos(b), -std::cos(a) * std::cos(b)));
    arc.push_back(centre + 0.4 * Vec3(0.0, std::sin(a), -std::cos(a)));
  }
  const SphereFit exact{centre, 0.4, 0.0};
  const SphereFit kept = pin_to_excitation(wide, exact, guess, 0.015);
  EXPECT_LT((kept.centre - centre).norm(), 1e-3);
  EXPECT_NEAR(kept.radius, 0.4, 1e-3);
  // The arc does not sweep x (spread 0): x takes the guess, y and z stay.
  const SphereFit pinned = pin_to_excitation(arc, exact, guess, 0.015);
  EXPECT_NEAR(pinned.centre.x(), guess.x(), 1e-9);
  EXPECT_NEAR(pinned.centre.y(), centre.y(), 1e-3);
  EXPECT_NEAR(pinned.centre.z(), centre.z(), 1e-3);
  // A leg that stood (every point in one place) takes the guess entirely.
  const std::vector<Vec3> still(20, centre + Vec3(0.0, 0.0, -0.4));
  const SphereFit stood = pin_to_excitation(still, exact, guess, 0.015);
  EXPECT_LT((stood.centre - guess).norm(), 1e-9);
  EXPECT_NEAR(stood.radius, (still.front() - guess).norm(), 1e-9);
  EXPECT_THROW((void)pin_to_excitation(std::vector<Vec3>{}, exact, guess, 0.015), std::invalid_argument);
}

TEST(RigidFit, MedianIsRobustToOutliers) {
  std::vector<double> v{1.0, 1.1, 0.9, 50.0, 1.05};
  EXPECT_DOUBLE_EQ(median(v), 1.05);
  std::vector<double> even{4.0, 1.0, 3.0, 2.0};
  EXPECT_DOUBLE_EQ(median(even), 2.5);
}

TEST(PosePrior, NearestNeighbourReturnsTheSampleAtItsKey) {
  std::vector<PosePrior::Key> keys;
  std::vector<JointArray<Vec3>> poses;
  for (int i = 0; i < 50; ++i) {
    PosePrior::Key k = PosePrior::Key::Zero();
    k(0) = 0.01 * i;
    keys.push_back(k);
    JointArray<Vec3> p;
    p.fill(Vec3::Zero());  // Eigen leaves a default-constructed Vec3 uninitialised
    p[1] = Vec3(0.0, 0.0, -0.01 * i);
    poses.push_back(p);
  }
  PosePrior prior;
  PosePriorOptions o;
  o.neighbours = 1;
  prior.build(keys, poses, 2, o);
  JointArray<Vec3> out{};
  prior.lookup(keys[17], out);
  EXPECT_NEAR(out[1].z(), -0.17, 1e-12);
  o.method = PriorMethod::Linear;
  prior.build(keys, poses, 2, o);
  prior.lookup(keys[33], out);
  EXPECT_NEAR(out[1].z(), -0.33, 1e-3);  // affine data; the ridge term biases slightly
  EXPECT_THROW(prior.build({}, {}, 2, o), std::invalid_argument);
  o.neighbours = 99;
  EXPECT_THROW(prior.build(keys, poses, 2, o), std::invalid_argument);
}

// The toe's height above the floor (session 13, round 2): stance and swing put the toe at the
// same place relative to the hip, the knee bent differently; only the toe's height (a key
// component, PosePriorOptions::toe_height_weight) tells them apart. With it the lookup returns
// each phase's knee; without it (weight 0) it averages the two.
TEST(PosePrior, ToeHeightSeparatesStanceFromSwingAtTheSameToe) {
  std::vector<PosePrior::Key> keys;
  std::vector<JointArray<Vec3>> poses;
  PosePriorOptions o;
  EXPECT_GT(o.toe_height_weight, 0.0);  // on by default
  for (int i = 0; i < 40; ++i) {
    const Vec3 toe(0.0, 0.01 * (i % 10), -0.85);
    const bool swing = i >= 20;
    const double height = swing ? 0.08 : 0.0;
    keys.push_back(PosePrior::make_key(toe, Vec3::Zero(), o, height, 0.0));
    JointArray<Vec3> p;
    p.fill(Vec3::Zero());  // Eigen leaves a default-constructed Vec3 uninitialised
    p[1] = Vec3(0.0, swing ? 0.10 : 0.02, -0.42);  // the swing knee further forward
    p[2] = toe;
    poses.push_back(p);
  }
  for (double weight : {o.toe_height_weight, 0.0}) {
    PosePriorOptions w = o;
    w.toe_height_weight = weight;
    std::vector<PosePrior::Key> k = keys;
    for (std::size_t i = 0; i < k.size(); ++i) {
      k[i] = PosePrior::make_key(k[i].head<3>(), Vec3::Zero(), w, i >= 20 ? 0.08 : 0.0, 0.0);
    }
    PosePrior prior;
    prior.build(k, poses, 3, w);
    JointArray<Vec3> out{};
    const Vec3 toe(0.0, 0.045, -0.85);
    prior.lookup(prior.make_key(toe, Vec3::Zero(), 0.0, 0.0), out);
    const double stance_knee = out[1].y();
    prior.lookup(prior.make_key(toe, Vec3::Zero(), 0.08, 0.0), out);
    const double swing_knee = out[1].y();
    prior.lookup(prior.make_key(toe, Vec3::Zero(), -0.01, 0.0), out);  // below the floor: clamped to it
    const double clamped_knee = out[1].y();
    if (weight > 0.0) {
      EXPECT_NEAR(stance_knee, 0.02, 1e-3) << weight;
      EXPECT_NEAR(swing_knee, 0.10, 1e-3) << weight;
      EXPECT_DOUBLE_EQ(clamped_knee, stance_knee) << weight;
    } else {
      EXPECT_DOUBLE_EQ(stance_knee, swing_knee) << weight;  // cannot tell them apart
    }
  }
}

// The k-NN slope term (session 11): the neighbours' mean pose is carried toward the query by a
// fraction of the affine map's slope. On poses that are an affine function of the key, with
// the query between sparse samples, plain k-NN is off by the neighbours' mean key's offset; the
// term removes that fraction of the error, all of it at fraction 1.
TEST(PosePrior, KnnSlopeTermInterpolatesBetweenSamples) {
  std::vector<PosePrior::Key> keys;
  std::vector<JointArray<Vec3>> poses;
  auto pose_of = [](const PosePrior::Key& k) {
    JointArray<Vec3> p;
    p.fill(Vec3::Zero());  // Eigen leaves a default-constructed Vec3 uninitialised
    p[1] = Vec3(0.5 * k(0) - 0.2 * k(3), 0.1 + k(1), -0.3 - 2.0 * k(0) + 0.7 * k(4));
    return p;
  };
  for (int i = 0; i < 40; ++i) {
    PosePrior::Key k;
    k << 0.05 * i, 0.02 * (i % 5), 0.0, 0.1 * ((i * 7) % 11), 0.03 * ((i * 3) % 7), 0.0, 0.0, 0.0;
    keys.push_back(k);
    poses.push_back(pose_of(k));
  }
  PosePrior::Key q;
  q << 0.512, 0.031, 0.0, 0.43, 0.05, 0.0, 0.0, 0.0;  // between samples
  const Vec3 truth = pose_of(q)[1];
  PosePriorOptions o;
  o.neighbours = 4;
  auto error = [&](double slope) {
    o.knn_slope = slope;
    PosePrior prior;
    prior.build(keys, poses, 2, o);
    JointArray<Vec3> out{};
    prior.lookup(q, out);
    return (out[1] - truth).norm();
  };
  const double plain = error(0.0);
  EXPECT_GT(plain, 0.01);  // measured 0.018
  // The ridge term of the affine fit biases it slightly (1e-6 per sample).
  EXPECT_NEAR(error(1.0), 0.0, 1e-3);
  EXPECT_NEAR(error(0.2), 0.8 * plain, 1e-3);
  EXPECT_LT(error(0.2), plain);
  // At a sample's own key the neighbours' mean key is that key (k = 1): no change.
  o.neighbours = 1;
  o.knn_slope = 0.2;
  PosePrior prior;
  prior.build(keys, poses, 2, o);
  JointArray<Vec3> out{};
  prior.lookup(keys[17], out);
  EXPECT_NEAR((out[1] - poses[17][1]).norm(), 0.0, 1e-12);
}

// Per-frame segment lengths (session 12): each sample carries its own lengths; the lookup
// interpolates them like the pose (neighbour weights and slope term) and clamps them to the
// samples' range. Lengths affine in the key, as the pose above: at a sample's key its own
// lengths, between samples the slope term's fraction of the way from the neighbours' mean to
// the truth, far outside the window the range's end.
TEST(PosePrior, LookedUpLengthsInterpolateTheSamplesLengths) {
  std::vector<PosePrior::Key> keys;
  std::vector<JointArray<Vec3>> poses;
  std::vector<JointArray<double>> lengths;
  auto lengths_of = [](const PosePrior::Key& k) {
    JointArray<double> l{};
    l[0] = 0.40 + 0.2 * k(0) - 0.05 * k(3);
    l[1] = 0.45 - 0.3 * k(0) + 0.1 * k(4);
    return l;
  };
  for (int i = 0; i < 40; ++i) {
    PosePrior::Key k;
    k << 0.05 * i, 0.02 * (i % 5), 0.0, 0.1 * ((i * 7) % 11), 0.03 * ((i * 3) % 7), 0.0, 0.0, 0.0;
    keys.push_back(k);
    JointArray<Vec3> p;
    p.fill(Vec3::Zero());  // Eigen leaves a default-constructed Vec3 uninitialised
    p[1] = Vec3(0.0, 0.0, -0.4);
    p[2] = Vec3(0.0, 0.0, -0.8);
    poses.push_back(p);
    lengths.push_back(lengths_of(k));
  }
  PosePriorOptions o;
  o.neighbours = 1;
  PosePrior prior;
  prior.build(keys, poses, 3, o);
  EXPECT_FALSE(prior.has_lengths());
  JointArray<Vec3> out{};
  JointArray<double> l{};
  l.fill(-1.0);
  prior.lookup(keys[17], out, l);  // built without lengths: left as they are
  EXPECT_EQ(l[0], -1.0);
  prior.build(keys, poses, 3, o, lengths);
  ASSERT_TRUE(prior.has_lengths());
  prior.lookup(keys[17], out, l);
  EXPECT_NEAR(l[0], lengths[17][0], 1e-12);
  EXPECT_NEAR(l[1], lengths[17][1], 1e-12);
  EXPECT_EQ(l[2], -1.0);  // only the chain's joint_count - 1 segments are written

  PosePrior::Key q;
  q << 0.512, 0.031, 0.0, 0.43, 0.05, 0.0, 0.0, 0.0;  // between samples
  const JointArray<double> truth = lengths_of(q);
  o.neighbours = 4;
  auto error = [&](double slope) {
    o.knn_slope = slope;
    prior.build(keys, poses, 3, o, lengths);
    prior.lookup(q, out, l);
    return std::hypot(l[0] - truth[0], l[1] - truth[1]);
  };
  const double plain = error(0.0);
  EXPECT_GT(plain, 1e-3);  // measured 0.002
  EXPECT_NEAR(error(1.0), 0.0, 1e-4);
  EXPECT_NEAR(error(0.2), 0.8 * plain, 1e-4);

  // Far outside the window the affine slope would extrapolate: clamped to the samples' range.
  o.knn_slope = 1.0;
  prior.build(keys, poses, 3, o, lengths);
  PosePrior::Key far = keys[39];
  far(0) += 10.0;
  prior.lookup(far, out, l);
  double lo = 1.0, hi = 0.0;
  for (const JointArray<double>& s : lengths) lo = std::min(lo, s[1]), hi = std::max(hi, s[1]);
  EXPECT_DOUBLE_EQ(l[1], lo);  // l[1] falls with k(0): the shortest sample
  EXPECT_LT(lo, hi);
  o.method = PriorMethod::Linear;
  prior.build(keys, poses, 3, o, lengths);
  prior.lookup(q, out, l);
  EXPECT_NEAR(l[0], truth[0], 1e-4);
  EXPECT_NEAR(l[1], truth[1], 1e-4);
  lengths.pop_back();
  EXPECT_THROW(prior.build(keys, poses, 3, o, lengths), std::invalid_argument);
}

// The mirror offset (session 13): the other leg's mirrored samples are not this leg's poses (the
// legs are not mirror images). Poses affine in the key; the mirrored samples' knee and heel are
// off by a constant, their toe is their key's toe as in the thesis prior. The offset is the
// option's fraction of minus that constant for the knee and heel, about zero for the toe, and
// exactly zero with the option at 0.
TEST(PosePrior, MirrorOffsetRecoversTheLegsConstantDifference) {
  auto key_of = [](int i, double phase) {
    PosePrior::Key k;
    k << 0.15 * std::sin(0.37 * i + phase), 0.10 * std::cos(0.23 * i + phase) - 0.05, -0.80 + 0.05 * std::sin(0.11 * i),
        0.08 * std::cos(0.37 * i + phase), 0.05 * std::sin(0.53 * i), 0.02 * std::cos(0.29 * i + phase), 0.0, 0.0;
    return k;
  };
  auto pose_of = [](const PosePrior::Key& k) {
    JointArray<Vec3> p;
    p.fill(Vec3::Zero());  // Eigen leaves a default-constructed Vec3 uninitialised
    p[1] = Vec3(0.02 + 0.3 * k(0) - 0.1 * k(3), 0.05 + 0.4 * k(0) + 0.2 * k(4), -0.42 + 0.1 * k(2));
    p[2] = Vec3(-0.01 + 0.6 * k(0), -0.03 + 0.8 * k(1) - 0.3 * k(3), -0.80 + 0.5 * (k(2) + 0.8));
    p[3] = k.head<3>();
    return p;
  };
  const Vec3 knee_shift(0.02, -0.01, 0.005);
  const Vec3 heel_shift(-0.03, 0.015, 0.0);
  std::vector<PosePrior::Key> own_keys, mirrored_keys;
  std::vector<JointArray<Vec3>> own_poses, mirrored_poses;
  for (int i = 0; i < 200; ++i) {
    own_keys.push_back(key_of(i, 0.0));
    own_poses.push_back(pose_of(own_keys.back()));
  }
  for (int i = 0; i < 400; ++i) {
    mirrored_keys.push_back(key_of(i, 1.3));  // other phases of the same pattern
    JointArray<Vec3> p = pose_of(mirrored_keys.back());
    p[1] += knee_shift;
    p[2] += heel_shift;
    mirrored_poses.push_back(p);
  }
  PosePriorOptions o;
  for (double fraction : {1.0, 0.5}) {
    o.mirror_offset = fraction;
    const JointArray<Vec3> offset =
        PosePrior::mirror_offset(own_keys, own_poses, mirrored_keys, mirrored_poses, 4, o);
    EXPECT_EQ(offset[0], Vec3::Zero()) << fraction;
    EXPECT_NEAR((offset[1] + fraction * knee_shift).norm(), 0.0, 2e-3) << fraction;
    EXPECT_NEAR((offset[2] + fraction * heel_shift).norm(), 0.0, 2e-3) << fraction;
    EXPECT_NEAR(offset[3].norm(), 0.0, 4e-3) << fraction;  // the lookup's own error: the toe is the key's
  }
  o.mirror_offset = 0.0;
  const JointArray<Vec3> none = PosePrior::mirror_offset(own_keys, own_poses, mirrored_keys, mirrored_poses, 4, o);
  for (std::size_t j = 0; j < 4; ++j) EXPECT_EQ(none[j], Vec3::Zero()) << j;
  o.mirror_offset = 0.5;
  own_poses.pop_back();
  EXPECT_THROW((void)PosePrior::mirror_offset(own_keys, own_poses, mirrored_keys, mirrored_poses, 4, o),
               std::invalid_argument);
}

}  // namespace
}  // namespace legik
