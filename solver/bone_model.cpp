#include "solver/bone_model.hpp"

#include <algorithm>
#include <stdexcept>

namespace legik {
namespace {

constexpr std::array<std::string_view, kBoneCount> kNames{
    "Hips",     "LeftUpperLeg",  "LeftLowerLeg",  "LeftFoot", "LeftToes",
    "RightUpperLeg", "RightLowerLeg", "RightFoot", "RightToes"};

constexpr std::array<Bone, kBoneCount> kAll{
    Bone::Hips,          Bone::LeftUpperLeg,  Bone::LeftLowerLeg, Bone::LeftFoot, Bone::LeftToes,
    Bone::RightUpperLeg, Bone::RightLowerLeg, Bone::RightFoot,    Bone::RightToes};

// Bone frame (right-handed, +Y up) directions of the rest pose, facing +Z.
const Vec3 kRight = -Vec3::UnitX();
const Vec3 kUp = Vec3::UnitY();
const Vec3 kForward = Vec3::UnitZ();

// Below these a direction is too short to define an axis.
constexpr double kMinLength = 1e-6;
constexpr double kMinAxis = 1e-3;
// Below this |bend normal| the leg's own axis is mixed with the pelvis' lateral axis.
constexpr double kWeakBend = 0.25;

std::size_t bone_index(Bone b) noexcept { return static_cast<std::size_t>(b); }

// The leg's four bones in order for side 0 (left) or 1 (right).
std::array<Bone, 4> leg_bones(std::size_t side) noexcept {
  if (side == 0) return {Bone::LeftUpperLeg, Bone::LeftLowerLeg, Bone::LeftFoot, Bone::LeftToes};
  return {Bone::RightUpperLeg, Bone::RightLowerLeg, Bone::RightFoot, Bone::RightToes};
}

Mat3 columns(const Vec3& a, const Vec3& b, const Vec3& c) noexcept {
  Mat3 m;
  m.col(0) = a;
  m.col(1) = b;
  m.col(2) = c;
  return m;
}

// Rest segment frames (the same columns as segment_frame() builds).
const Mat3& rest_limb() noexcept {  // thigh and shank: axis, down, forward
  static const Mat3 m = columns(kRight, -kUp, kForward);
  return m;
}
const Mat3& rest_foot() noexcept {  // foot: axis, forward, up
  static const Mat3 m = columns(kRight, kForward, kUp);
  return m;
}
const Mat3& rest_hips() noexcept {  // right, forward, up
  static const Mat3 m = columns(kRight, kForward, kUp);
  return m;
}

// Columns: `axis` made perpendicular to `dir`, `dir`, and their cross product. False when the
// axis runs along the segment.
bool segment_frame(const Vec3& dir, const Vec3& axis, Mat3& out) noexcept {
  const Vec3 a = axis - axis.dot(dir) * dir;
  if (!(a.norm() > kMinAxis)) return false;
  const Vec3 x = a.normalized();
  out = columns(x, dir, x.cross(dir));
  return true;
}

bool unit(const Vec3& v, Vec3& out) noexcept {
  const double n = v.norm();
  if (!(n > kMinLength) || !v.allFinite()) return false;
  out = v / n;
  return true;
}

Quat delta(const Mat3& frame, const Mat3& rest) noexcept {
  return Quat(Mat3(frame * rest.transpose())).normalized();
}

double span_length(const std::vector<double>& lengths, std::size_t from, std::size_t to) {
  double sum = 0.0;
  for (std::size_t i = from; i < to && i < lengths.size(); ++i) sum += lengths[i];
  return sum;
}

// One leg's per-frame quantities before the Hips are known.
struct LegFrame {
  bool ok = false;
  Vec3 upper, lower, foot, toes;
  Vec3 d1, d2, d3;  // thigh, shank, foot directions (d3 only with toes)
  bool has_toes = false;
  Vec3 bend = Vec3::Zero();  // the leg's own bend axis estimate, pointing to the subject's right
};

LegFrame leg_frame(const LegBoneJoints& m, const LegChainPose& leg) noexcept {
  LegFrame f;
  const std::size_t n = leg.joints.size();
  if (!leg.solved || m.upper >= n || m.lower >= n || m.foot >= n) return f;
  f.upper = leg.joints[m.upper];
  f.lower = leg.joints[m.lower];
  f.foot = leg.joints[m.foot];
  if (!unit(f.lower - f.upper, f.d1) || !unit(f.foot - f.lower, f.d2)) return f;
  // The knee bends backwards, the ankle forwards: -d1 x d2 and d2 x d3 both point right.
  f.bend = -f.d1.cross(f.d2);
  if (m.toes < n) {
    f.toes = leg.joints[m.toes];
    if (!unit(f.toes - f.foot, f.d3)) return f;
    f.has_toes = true;
    f.bend += f.d2.cross(f.d3);
  }
  f.ok = true;
  return f;
}

}  // namespace

std::string_view bone_name(Bone b) noexcept { return kNames[bone_index(b)]; }

Bone bone_parent(Bone b) noexcept {
  switch (b) {
    case Bone::Hips:
    case Bone::LeftUpperLeg:
    case Bone::RightUpperLeg: return Bone::Hips;
    case Bone::LeftLowerLeg: return Bone::LeftUpperLeg;
    case Bone::LeftFoot: return Bone::LeftLowerLeg;
    case Bone::LeftToes: return Bone::LeftFoot;
    case Bone::RightLowerLeg: return Bone::RightUpperLeg;
    case Bone::RightFoot: return Bone::RightLowerLeg;
    case Bone::RightToes: return Bone::RightFoot;
  }
  return Bone::Hips;
}

const std::array<Bone, kBoneCount>& all_bones() noexcept { return kAll; }

LegBoneJoints leg_bone_joints(std::span<const std::string> roles) {
  std::size_t knee = kNoJoint;
  for (std::size_t j = 0; j < roles.size(); ++j) {
    if (roles[j] == "knee" || roles[j] == "knee_marker") {
      knee = j;
      break;
    }
  }
  if (knee == kNoJoint && roles.size() == 3) knee = 1;
  if (knee == kNoJoint || knee == 0 || knee + 1 >= roles.size()) {
    throw std::invalid_argument("bone model: the chain has no knee with a joint on each side");
  }
  LegBoneJoints m;
  m.upper = knee - 1;
  m.lower = knee;
  m.foot = knee + 1;
  if (knee + 2 < roles.size()) m.toes = knee + 2;
  return m;
}

bool BoneModel::has(Bone b) const noexcept {
  if (b == Bone::Hips) return true;
  const LegBoneJoints& m = legs_[bone_index(b) <= bone_index(Bone::LeftToes) ? 0 : 1];
  switch (b) {
    case Bone::LeftUpperLeg:
    case Bone::RightUpperLeg: return m.upper != kNoJoint;
    case Bone::LeftLowerLeg:
    case Bone::RightLowerLeg: return m.lower != kNoJoint;
    case Bone::LeftFoot:
    case Bone::RightFoot: return m.foot != kNoJoint;
    default: return m.toes != kNoJoint;
  }
}

BoneRest BoneModel::rest(const std::array<std::vector<double>, 2>& lengths, double hip_width) const {
  BoneRest r;
  double height = 0.0;
  for (std::size_t side = 0; side < 2; ++side) {
    const LegBoneJoints& m = legs_[side];
    const auto bones = leg_bones(side);
    const double lateral = (side == 0 ? -0.5 : 0.5) * hip_width;
    r.offset[bone_index(bones[0])] = lateral * kRight;
    r.offset[bone_index(bones[1])] = -span_length(lengths[side], m.upper, m.lower) * kUp;
    r.offset[bone_index(bones[2])] = -span_length(lengths[side], m.lower, m.foot) * kUp;
    if (m.toes != kNoJoint) {
      r.offset[bone_index(bones[3])] = span_length(lengths[side], m.foot, m.toes) * kForward;
    }
    for (std::size_t i = 0; i < 4; ++i) r.present[bone_index(bones[i])] = has(bones[i]);
    height += 0.5 * span_length(lengths[side], m.upper, m.foot);
  }
  r.present[bone_index(Bone::Hips)] = true;
  r.hips_height = height;
  r.offset[bone_index(Bone::Hips)] = height * kUp;
  return r;
}

std::array<std::vector<Vec3>, 2> BoneModel::rest_joints(
    const BoneRest& r, const std::array<std::size_t, 2>& joint_counts) const {
  std::array<std::vector<Vec3>, 2> out;
  const Vec3 hips = r.offset[bone_index(Bone::Hips)];
  for (std::size_t side = 0; side < 2; ++side) {
    const LegBoneJoints& m = legs_[side];
    const auto bones = leg_bones(side);
    const std::size_t n = joint_counts[side];
    std::vector<Vec3>& p = out[side];
    p.assign(n, Vec3::Zero());
    if (m.upper >= n) continue;
    p[m.upper] = hips + r.offset[bone_index(bones[0])];
    // Joints above the thigh's origin (a 5-joint chain's root) stand 0.1 m apart above it.
    for (std::size_t j = m.upper; j-- > 0;) p[j] = p[j + 1] + 0.1 * kUp;
    // Between bone origins the joints lie evenly along the bone.
    const auto fill = [&p, n](std::size_t from, std::size_t to, const Vec3& offset) {
      if (from >= n || to >= n) return;
      for (std::size_t j = from + 1; j <= to; ++j) {
        p[j] = p[from] + offset * static_cast<double>(j - from) / static_cast<double>(to - from);
      }
    };
    fill(m.upper, m.lower, r.offset[bone_index(bones[1])]);
    fill(m.lower, m.foot, r.offset[bone_index(bones[2])]);
    if (m.toes != kNoJoint) fill(m.foot, m.toes, r.offset[bone_index(bones[3])]);
    for (std::size_t j = std::max(m.foot, m.toes == kNoJoint ? m.foot : m.toes) + 1; j < n; ++j) {
      p[j] = p[j - 1] + 0.05 * kForward;
    }
  }
  return out;
}

void BoneModel::pose(const std::array<LegChainPose, 2>& chains, BoneFrame& out) const noexcept {
  for (BonePose& b : out) b = BonePose{};
  const std::array<LegFrame, 2> frames{leg_frame(legs_[0], chains[0]), leg_frame(legs_[1], chains[1])};

  // Hips: between the two thighs' origins, lateral axis from one to the other (or, when both
  // chains start at one point, from the legs' bend axes), forward horizontal.
  BonePose& hips = out[bone_index(Bone::Hips)];
  Vec3 right = Vec3::Zero();
  if (frames[0].ok && frames[1].ok) {
    const Vec3 across = frames[1].upper - frames[0].upper;
    const Vec3 lateral_raw = across.norm() > 0.01 ? across : Vec3(frames[0].bend + frames[1].bend);
    Vec3 lateral;
    Vec3 forward;
    if (lateral_raw.norm() > kMinAxis && unit(lateral_raw, lateral) &&
        unit(kUp.cross(lateral), forward)) {
      right = lateral;
      hips.pos = 0.5 * (frames[0].upper + frames[1].upper);
      hips.rot = delta(columns(lateral, forward, lateral.cross(forward)), rest_hips());
      hips.tracked = true;
    }
  }

  for (std::size_t side = 0; side < 2; ++side) {
    const LegFrame& f = frames[side];
    if (!f.ok) continue;
    // The leg's own bend axis; a nearly straight leg (no foot to bend against) leans on the
    // pelvis' lateral axis instead, continuously.
    const Vec3 axis = f.bend + std::max(0.0, kWeakBend - f.bend.norm()) * right;
    const auto bones = leg_bones(side);
    Mat3 thigh;
    Mat3 shank;
    if (!segment_frame(f.d1, axis, thigh) || !segment_frame(f.d2, axis, shank)) continue;
    BonePose& upper = out[bone_index(bones[0])];
    upper = {true, false, f.upper, delta(thigh, rest_limb())};
    BonePose& lower = out[bone_index(bones[1])];
    lower = {true, false, f.lower, delta(shank, rest_limb())};
    Mat3 foot;
    if (!f.has_toes || !segment_frame(f.d3, axis, foot)) continue;
    BonePose& foot_bone = out[bone_index(bones[2])];
    foot_bone = {true, false, f.foot, delta(foot, rest_foot())};
    BonePose& toes = out[bone_index(bones[3])];
    toes = {true, false, f.toes, foot_bone.rot};
  }

  hips.local_tracked = hips.tracked;
  hips.local_pos = hips.pos;
  hips.local_rot = hips.rot;
  for (Bone b : kAll) {
    if (b == Bone::Hips) continue;
    BonePose& c = out[bone_index(b)];
    const BonePose& p = out[bone_index(bone_parent(b))];
    if (!c.tracked || !p.tracked) continue;
    const Quat inv = p.rot.conjugate();
    c.local_rot = (inv * c.rot).normalized();
    c.local_pos = inv * (c.pos - p.pos);
    c.local_tracked = true;
  }
}

}  // namespace legik
