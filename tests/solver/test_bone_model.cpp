// The bone model: rest pose = identity, local chains rebuild the global joints, the knee flexion
// read back from LowerLeg matches the synthesizer's truth, unsolved chains give untracked bones,
// and every leg model legikd runs maps onto the bones.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "solver/bone_model.hpp"
#include "solver/leg_model.hpp"
#include "solver/synthetic_trial.hpp"
#include "tests/support/alloc_guard.hpp"

namespace legik {
namespace {

const std::vector<std::string> kThesisRoles{"origin", "knee", "heel", "toe"};
const std::vector<std::string> kTrackedRoles{"hip", "knee_marker", "ankle"};
const std::vector<std::string> kFiveRoles{"root", "origin", "knee", "heel", "toe"};

// Synthetic world (Z up, X forward, Y left) -> bone frame (Y up, right-handed).
Vec3 to_bone_frame(const Vec3& p) { return {p.x(), p.z(), -p.y()}; }

const Trial& walk() {
  static const Trial trial = [] {
    SynthOptions o;
    o.seconds = 3.0;
    return make_synthetic_trial(o);
  }();
  return trial;
}

// The true hip, knee, ankle and toe joint centres of leg `side` at frame k, in the bone frame.
std::vector<Vec3> true_joints(const Trial& t, std::size_t k, std::size_t side) {
  const std::string s = side == 0 ? "L" : "R";
  std::vector<Vec3> out;
  for (const char* j : {"HJC", "KJC", "AJC", "TJC"}) {
    out.push_back(to_bone_frame(to_vec(t.frame(k)[*t.find(s + j)])));
  }
  return out;
}

BoneModel model_for(const std::vector<std::string>& roles) {
  return BoneModel({leg_bone_joints(roles), leg_bone_joints(roles)});
}

BoneFrame pose_of(const BoneModel& m, const std::vector<Vec3>& left, const std::vector<Vec3>& right,
                  bool left_solved = true, bool right_solved = true) {
  BoneFrame f;
  m.pose({LegChainPose{left, left_solved}, LegChainPose{right, right_solved}}, f);
  return f;
}

const BonePose& bone(const BoneFrame& f, Bone b) { return f[static_cast<std::size_t>(b)]; }

// Rebuilds every tracked bone's global position from the Hips through the local poses.
std::array<Vec3, kBoneCount> rebuild(const BoneFrame& f) {
  std::array<Vec3, kBoneCount> pos{};
  std::array<Quat, kBoneCount> rot{};
  for (Bone b : all_bones()) {
    const auto i = static_cast<std::size_t>(b);
    const BonePose& p = f[i];
    if (b == Bone::Hips) {
      pos[i] = p.local_pos;
      rot[i] = p.local_rot;
      continue;
    }
    const auto parent = static_cast<std::size_t>(bone_parent(b));
    pos[i] = pos[parent] + rot[parent] * p.local_pos;
    rot[i] = rot[parent] * p.local_rot;
  }
  return pos;
}

// Knee flexion (degrees, backwards bend > 0) from the LowerLeg's local rotation: the shank's
// rest direction (down) turned into the thigh's rest frame.
double knee_flexion_deg(const BonePose& lower) {
  const Vec3 v = lower.local_rot * Vec3(0.0, -1.0, 0.0);
  return std::atan2(-v.z(), -v.y()) * 180.0 / std::numbers::pi;
}

TEST(BoneModel, MapsChainRolesToBones) {
  const LegBoneJoints thesis = leg_bone_joints(kThesisRoles);
  EXPECT_EQ(thesis.upper, 0u);
  EXPECT_EQ(thesis.lower, 1u);
  EXPECT_EQ(thesis.foot, 2u);
  EXPECT_EQ(thesis.toes, 3u);
  const LegBoneJoints tracked = leg_bone_joints(kTrackedRoles);
  EXPECT_EQ(tracked.lower, 1u);
  EXPECT_EQ(tracked.toes, kNoJoint);
  // The tracked model's chain as it runs: the toe after the ankle gives Foot and Toes.
  const LegBoneJoints tracked_toe = leg_bone_joints(std::vector<std::string>{"hip", "knee_marker", "ankle", "toe"});
  EXPECT_EQ(tracked_toe.upper, 0u);
  EXPECT_EQ(tracked_toe.lower, 1u);
  EXPECT_EQ(tracked_toe.foot, 2u);
  EXPECT_EQ(tracked_toe.toes, 3u);
  const LegBoneJoints five = leg_bone_joints(kFiveRoles);
  EXPECT_EQ(five.upper, 1u);
  EXPECT_EQ(five.toes, 4u);
  const std::vector<std::string> no_knee{"origin", "joint", "joint", "toe"};
  EXPECT_THROW((void)leg_bone_joints(no_knee), std::invalid_argument);
  EXPECT_EQ(bone_name(Bone::LeftUpperLeg), "LeftUpperLeg");
  EXPECT_EQ(bone_name(Bone::RightToes), "RightToes");
  EXPECT_EQ(bone_parent(Bone::RightFoot), Bone::RightLowerLeg);
}

TEST(BoneModel, RestPoseGivesIdentityRotations) {
  for (const auto* roles : {&kThesisRoles, &kTrackedRoles, &kFiveRoles}) {
    SCOPED_TRACE(roles->front() + " chain of " + std::to_string(roles->size()));
    const BoneModel m = model_for(*roles);
    const std::vector<double> lengths{0.43, 0.42, 0.2, 0.1};
    const BoneRest rest = m.rest({lengths, lengths}, 0.2);
    const auto joints = m.rest_joints(rest, {roles->size(), roles->size()});
    const BoneFrame f = pose_of(m, joints[0], joints[1]);
    for (Bone b : all_bones()) {
      const BonePose& p = bone(f, b);
      const auto i = static_cast<std::size_t>(b);
      SCOPED_TRACE(std::string(bone_name(b)));
      EXPECT_EQ(p.tracked, m.has(b) && (roles->size() != 3 || (b != Bone::LeftFoot && b != Bone::RightFoot)));
      if (!p.tracked) continue;
      EXPECT_LT(p.rot.angularDistance(Quat::Identity()), 1e-9);
      EXPECT_LT(p.local_rot.angularDistance(Quat::Identity()), 1e-9);
      EXPECT_LT((p.local_pos - rest.offset[i]).norm(), 1e-12);
    }
  }
}

TEST(BoneModel, RestOffsetsComeFromCalibration) {
  const BoneModel m = model_for(kThesisRoles);
  const BoneRest rest = m.rest({std::vector<double>{0.40, 0.41, 0.20}, std::vector<double>{0.42, 0.43, 0.21}}, 0.24);
  EXPECT_TRUE(rest.offset[static_cast<std::size_t>(Bone::LeftUpperLeg)].isApprox(Vec3(0.12, 0, 0)));
  EXPECT_TRUE(rest.offset[static_cast<std::size_t>(Bone::RightUpperLeg)].isApprox(Vec3(-0.12, 0, 0)));
  EXPECT_TRUE(rest.offset[static_cast<std::size_t>(Bone::RightLowerLeg)].isApprox(Vec3(0, -0.42, 0)));
  EXPECT_TRUE(rest.offset[static_cast<std::size_t>(Bone::LeftFoot)].isApprox(Vec3(0, -0.41, 0)));
  EXPECT_TRUE(rest.offset[static_cast<std::size_t>(Bone::RightToes)].isApprox(Vec3(0, 0, 0.21)));
  EXPECT_NEAR(rest.hips_height, 0.5 * (0.81 + 0.85), 1e-12);
}

TEST(BoneModel, LocalChainsRebuildTheGlobalJoints) {
  const BoneModel m = model_for(kThesisRoles);
  const Trial& t = walk();
  for (std::size_t k = 0; k < t.frame_count; k += 7) {
    const auto left = true_joints(t, k, 0);
    const auto right = true_joints(t, k, 1);
    const BoneFrame f = pose_of(m, left, right);
    const auto pos = rebuild(f);
    for (std::size_t side = 0; side < 2; ++side) {
      const auto& joints = side == 0 ? left : right;
      const Bone first = side == 0 ? Bone::LeftUpperLeg : Bone::RightUpperLeg;
      for (std::size_t j = 0; j < 4; ++j) {
        const auto i = static_cast<std::size_t>(first) + j;
        ASSERT_TRUE(f[i].local_tracked) << "frame " << k << " bone " << bone_name(static_cast<Bone>(i));
        EXPECT_LT((pos[i] - joints[j]).norm(), 1e-6) << "frame " << k << " bone " << bone_name(static_cast<Bone>(i));
      }
    }
    EXPECT_LT((pos[0] - 0.5 * (left[0] + right[0])).norm(), 1e-6);
  }
}

TEST(BoneModel, SharedRootChainsRebuildTheGlobalJoints) {
  // The thesis model's sacrum variant: both chains start at one point.
  const BoneModel m = model_for(kThesisRoles);
  const Trial& t = walk();
  for (std::size_t k = 0; k < t.frame_count; k += 11) {
    auto left = true_joints(t, k, 0);
    auto right = true_joints(t, k, 1);
    left[0] = right[0] = 0.5 * (left[0] + right[0]);
    const BoneFrame f = pose_of(m, left, right);
    ASSERT_TRUE(bone(f, Bone::Hips).tracked) << "frame " << k;
    const auto pos = rebuild(f);
    EXPECT_LT((pos[static_cast<std::size_t>(Bone::RightToes)] - right[3]).norm(), 1e-6);
    EXPECT_LT((pos[static_cast<std::size_t>(Bone::LeftLowerLeg)] - left[1]).norm(), 1e-6);
    // The walk goes along the synthetic +X: the Hips face +X of the bone frame.
    const Vec3 forward = bone(f, Bone::Hips).rot * Vec3::UnitZ();
    EXPECT_GT(forward.x(), 0.9) << "frame " << k;
  }
}

TEST(BoneModel, KneeFlexionFromLowerLegMatchesTheSynthesizer) {
  const BoneModel m = model_for(kThesisRoles);
  const Trial& t = walk();
  const double cycle = gait_cycle_seconds(Motion::Walk);
  double worst = 0.0;
  for (std::size_t k = 0; k < t.frame_count; ++k) {
    const BoneFrame f = pose_of(m, true_joints(t, k, 0), true_joints(t, k, 1));
    const double phase = static_cast<double>(k) / t.rate / cycle;
    for (std::size_t side = 0; side < 2; ++side) {
      // The right leg is at phase t / T, the left half a cycle later.
      const double leg_phase = std::fmod(phase + (side == 0 ? 0.5 : 0.0), 1.0);
      const double truth = gait_angles(Motion::Walk, leg_phase).knee_flexion;
      const BonePose& lower = bone(f, side == 0 ? Bone::LeftLowerLeg : Bone::RightLowerLeg);
      ASSERT_TRUE(lower.local_tracked);
      const double err = std::abs(knee_flexion_deg(lower) - truth);
      EXPECT_LT(err, 1.0) << "frame " << k << " side " << side << " truth " << truth;
      worst = std::max(worst, err);
    }
  }
  RecordProperty("worst_knee_error_deg", std::to_string(worst));
}

TEST(BoneModel, UnsolvedChainGivesUntrackedBones) {
  const BoneModel m = model_for(kThesisRoles);
  const Trial& t = walk();
  const BoneFrame f = pose_of(m, true_joints(t, 10, 0), true_joints(t, 10, 1), true, false);
  for (Bone b : {Bone::RightUpperLeg, Bone::RightLowerLeg, Bone::RightFoot, Bone::RightToes, Bone::Hips}) {
    EXPECT_FALSE(bone(f, b).tracked) << bone_name(b);
    EXPECT_FALSE(bone(f, b).local_tracked) << bone_name(b);
  }
  EXPECT_TRUE(bone(f, Bone::LeftUpperLeg).tracked);
  EXPECT_FALSE(bone(f, Bone::LeftUpperLeg).local_tracked);  // its parent, the Hips, is not
  EXPECT_TRUE(bone(f, Bone::LeftLowerLeg).local_tracked);
  // A chain "solved" with a missing joint is untracked too, never a made-up pose.
  auto right = true_joints(t, 10, 1);
  right[2] = Vec3::Constant(std::nan(""));
  const BoneFrame g = pose_of(m, true_joints(t, 10, 0), right);
  EXPECT_FALSE(bone(g, Bone::RightLowerLeg).tracked);
  EXPECT_FALSE(bone(g, Bone::Hips).tracked);
}

TEST(BoneModel, PoseDoesNotAllocate) {
  const BoneModel m = model_for(kThesisRoles);
  const auto left = true_joints(walk(), 5, 0);
  const auto right = true_joints(walk(), 5, 1);
  BoneFrame f;
  const test::AllocGuard guard;
  m.pose({LegChainPose{left, true}, LegChainPose{right, true}}, f);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(f[0].tracked);
}

// Every leg model legikd can run live: its layout's joints map onto the bones and a solved
// frame of the synthetic walk tracks them (the tracked model has no toe: its Foot has no
// orientation and stays untracked).
TEST(BoneModel, EveryLegModelMapsOntoTheBones) {
  const Trial& t = walk();
  std::vector<LegModelConfig> configs;
  for (ThesisVariant v : {ThesisVariant::Unconstrained, ThesisVariant::Sacrum, ThesisVariant::Constrained,
                          ThesisVariant::Prior}) {
    LegModelConfig c;
    c.variant = v;
    configs.push_back(c);
  }
  LegModelConfig tracked;
  tracked.model = LegModelKind::Tracked;
  configs.push_back(tracked);
  for (const LegModelConfig& c : configs) {
    SCOPED_TRACE(std::string(to_string(c.model)) + " " + std::string(to_string(c.variant)));
    LegTracker tracker(c, t.labels);
    (void)tracker.calibrate(t);
    const auto& layouts = tracker.layouts();
    const BoneModel m({leg_bone_joints(layouts[0].joint_names), leg_bone_joints(layouts[1].joint_names)});
    FrameResult r;
    const std::size_t k = t.frame_count - 20;
    tracker.solve(t.frame(k), r);
    std::array<std::vector<Vec3>, 2> joints;
    for (std::size_t leg = 0; leg < 2; ++leg) {
      for (std::size_t j = 0; j < r.legs[leg].joint_count; ++j) joints[leg].push_back(to_bone_frame(r.legs[leg].joints[j]));
    }
    const BoneFrame f = pose_of(m, joints[0], joints[1], r.legs[0].status != SolveStatus::InvalidInput,
                                r.legs[1].status != SolveStatus::InvalidInput);
    // Every model gives all nine bones: the tracked model's chain ends at the foot body's toe.
    for (Bone b : all_bones()) EXPECT_TRUE(bone(f, b).local_tracked) << bone_name(b);
    EXPECT_LT((rebuild(f)[static_cast<std::size_t>(Bone::LeftLowerLeg)] - joints[0][m.legs()[0].lower]).norm(), 1e-6);
  }
}

}  // namespace
}  // namespace legik
