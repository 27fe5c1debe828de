#pragma once

// The bone model every avatar output shares (docs/avatar-outputs.md): the leg bones of a Unity
// humanoid (Hips; Left/Right UpperLeg, LowerLeg, Foot, Toes), placed on the joints of the two
// solved chains. No I/O.
//
// Axes: the "bone frame" is right-handed, +Y up, metres; the rest pose stands upright facing +Z
// (so the subject's right is -X). In it every bone's rotation is the identity. Per frame each
// bone has a segment frame R(t) built from its joints (columns: the leg's bend axis pointing to
// the subject's right, the segment direction, their cross product); its global rotation is
// Δ = R(t) · R(rest)⁻¹, its local rotation under the parent Δ_p⁻¹ · Δ_c and its local position
// Δ_p⁻¹ · (p_c − p_p), which for a rigid segment is its calibrated rest offset.
//
// legik's leg models have no toe joint (nothing is measured beyond the toe tip; the tracked
// model's chain ends at its foot body's toe marker): the Toes bone (where a chain has a toe) is rigid with
// the Foot (local rotation identity), placed at the solved toe. A bone needs its chain solved
// this frame and the joint after its origin (Foot needs a toe): otherwise it is untracked.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "solver/types.hpp"

namespace legik {

enum class Bone : std::uint8_t {
  Hips,
  LeftUpperLeg,
  LeftLowerLeg,
  LeftFoot,
  LeftToes,
  RightUpperLeg,
  RightLowerLeg,
  RightFoot,
  RightToes,
};
inline constexpr std::size_t kBoneCount = 9;

//! Unity HumanBodyBones names: "Hips", "LeftUpperLeg", ...
[[nodiscard]] std::string_view bone_name(Bone b) noexcept;
//! The parent bone; Hips is its own parent (the root).
[[nodiscard]] Bone bone_parent(Bone b) noexcept;
//! Every bone, parents before children.
[[nodiscard]] const std::array<Bone, kBoneCount>& all_bones() noexcept;

inline constexpr std::size_t kNoJoint = static_cast<std::size_t>(-1);

//! Which joint of one leg's chain each of its bones starts at (kNoJoint: the chain has none).
struct LegBoneJoints {
  std::size_t upper = kNoJoint;  //!< UpperLeg: the hip end of the thigh
  std::size_t lower = kNoJoint;  //!< LowerLeg: the knee
  std::size_t foot = kNoJoint;   //!< Foot: the ankle or heel
  std::size_t toes = kNoJoint;   //!< Toes: the toe
};

//! Maps a chain's joint roles (LegLayout::joint_names) to bones: the knee is the joint named
//! "knee" or "knee_marker" (a 3-joint chain without one: the middle joint); UpperLeg starts at
//! the joint before it, Foot at the one after, Toes at the one after that. The thesis model's
//! origin-knee-heel-toe gives all four, the tracked model's hip-knee_marker-ankle three.
//! Throws std::invalid_argument when no knee with a joint on each side can be found.
[[nodiscard]] LegBoneJoints leg_bone_joints(std::span<const std::string> joint_roles);

//! One leg's chain for one frame, in the bone frame.
struct LegChainPose {
  std::span<const Vec3> joints;  //!< root -> tip
  bool solved = false;           //!< the chain was solved this frame
};

struct BonePose {
  bool tracked = false;         //!< global pose valid this frame
  bool local_tracked = false;   //!< local pose valid (the bone and its parent tracked)
  Vec3 pos = Vec3::Zero();      //!< origin, bone frame
  Quat rot = Quat::Identity();  //!< Δ: identity in the rest pose
  Vec3 local_pos = Vec3::Zero();   //!< Δ_p⁻¹ (p − p_p); Hips: = pos
  Quat local_rot = Quat::Identity();  //!< Δ_p⁻¹ Δ; Hips: = rot
};

using BoneFrame = std::array<BonePose, kBoneCount>;

//! The rest pose of a subject: each bone's offset from its parent's origin (bone frame, rest
//! orientation) and whether the subject has that bone.
struct BoneRest {
  std::array<Vec3, kBoneCount> offset{};
  std::array<bool, kBoneCount> present{};
  double hips_height = 0.0;  //!< metres: the Hips' rest height above the ankles (thigh + shank)
};

class BoneModel {
 public:
  explicit BoneModel(const std::array<LegBoneJoints, 2>& legs) noexcept : legs_(legs) {}

  [[nodiscard]] const std::array<LegBoneJoints, 2>& legs() const noexcept { return legs_; }
  //! Whether the chains have the bone at all (Hips always).
  [[nodiscard]] bool has(Bone b) const noexcept;

  //! The rest pose from calibration: per leg the chain's segment lengths (LegLayout) and the
  //! distance between the two chains' roots (0 when both start at the sacrum).
  [[nodiscard]] BoneRest rest(const std::array<std::vector<double>, 2>& segment_lengths,
                              double hip_width) const;
  //! The chains' joints in the rest pose `r` (what pose() turns into identity rotations); joints
  //! that are no bone's origin (a 5-joint chain's root) lie on the bone before them.
  [[nodiscard]] std::array<std::vector<Vec3>, 2> rest_joints(
      const BoneRest& r, const std::array<std::size_t, 2>& joint_counts) const;

  //! Every bone's global and local pose for one frame. Never allocates.
  void pose(const std::array<LegChainPose, 2>& legs, BoneFrame& out) const noexcept;

 private:
  std::array<LegBoneJoints, 2> legs_;
};

}  // namespace legik
