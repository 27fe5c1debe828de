// legikd's NatNet server output without sockets: golden bytes of SERVERINFO, MODELDEF (the
// marker set and the 21-bone skeleton) and one frame with the skeleton at NatNet 3.1 and 4.1,
// written here by hand from docs/natnet-protocol.md (never by the encoder) and parsed back with
// our parser; bone names per naming convention; the SetProperty commands; local and global
// coordinates against the bone model's poses (the local chain rebuilds the global one to 1e-6).

#include "server/natnet_skeleton.hpp"

#include <bit>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "protocol/natnet_encoder.hpp"
#include "protocol/natnet_parser.hpp"
#include "protocol/natnet_trial.hpp"
#include "server/natnet_server.hpp"
#include "solver/synthetic_trial.hpp"

namespace legik::server {
namespace {

namespace nn = natnet;

// Little-endian bytes written one field at a time, as natnet-protocol.md lists them.
class Bytes {
 public:
  void u8(std::uint8_t v) { b_.push_back(static_cast<std::byte>(v)); }
  void u16(std::uint16_t v) { le(v, 2); }
  void i16(std::int16_t v) { le(static_cast<std::uint16_t>(v), 2); }
  void i32(std::int32_t v) { le(static_cast<std::uint32_t>(v), 4); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void f32(float v) { le(std::bit_cast<std::uint32_t>(v), 4); }
  void f64(double v) { le(std::bit_cast<std::uint64_t>(v), 8); }
  void cstr(const std::string& s) {
    for (char c : s) u8(static_cast<std::uint8_t>(c));
    u8(0);
  }
  //! An i32 placeholder; close() writes the bytes after it into it (4.1 byte counts, nDataBytes).
  std::size_t open(std::size_t width = 4) {
    const std::size_t at = b_.size();
    le(0, width);
    return at;
  }
  void close(std::size_t at, std::size_t width = 4) {
    const std::uint64_t n = b_.size() - at - width;
    for (std::size_t i = 0; i < width; ++i) b_[at + i] = static_cast<std::byte>((n >> (8 * i)) & 0xFF);
  }
  [[nodiscard]] const std::vector<std::byte>& bytes() const { return b_; }

 private:
  void le(std::uint64_t v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) b_.push_back(static_cast<std::byte>((v >> (8 * i)) & 0xFF));
  }
  std::vector<std::byte> b_;
};

// The 21 bones as the docs list them (Motive names, parent ids) and the default rest offsets of
// a 1.75 m subject (left = +X, Y up).
struct ExpectedBone {
  const char* name;
  std::int32_t parent;
  float x, y, z;
};
const std::vector<ExpectedBone> kBones{
    {"Hip", 0, 0, 0.99F, 0},          {"Ab", 1, 0, 0.09F, 0},          {"Chest", 2, 0, 0.20F, 0},
    {"Neck", 3, 0, 0.23F, 0},         {"Head", 4, 0, 0.10F, 0},        {"LShoulder", 3, 0.04F, 0.18F, 0},
    {"LUArm", 6, 0.14F, 0, 0},        {"LFArm", 7, 0.28F, 0, 0},       {"LHand", 8, 0.25F, 0, 0},
    {"RShoulder", 3, -0.04F, 0.18F, 0}, {"RUArm", 10, -0.14F, 0, 0},   {"RFArm", 11, -0.28F, 0, 0},
    {"RHand", 12, -0.25F, 0, 0},      {"LThigh", 1, 0.09F, -0.06F, 0}, {"LShin", 14, 0, -0.43F, 0},
    {"LFoot", 15, 0, -0.42F, 0},      {"RThigh", 1, -0.09F, -0.06F, 0}, {"RShin", 17, 0, -0.43F, 0},
    {"RFoot", 18, 0, -0.42F, 0},      {"LToe", 16, 0, -0.06F, 0.14F},  {"RToe", 19, 0, -0.06F, 0.14F},
};

constexpr nn::NatNetVersion k31{3, 1};
constexpr nn::NatNetVersion k41{4, 1};

void header(Bytes& b, nn::MessageId id) { b.u16(static_cast<std::uint16_t>(id)); }

std::string hex_diff(const std::vector<std::byte>& got, const std::vector<std::byte>& want) {
  std::size_t i = 0;
  while (i < got.size() && i < want.size() && got[i] == want[i]) ++i;
  return "first difference at byte " + std::to_string(i) + " of " + std::to_string(want.size()) +
         " (got " + std::to_string(got.size()) + " bytes)";
}

class NatNetGolden : public ::testing::TestWithParam<nn::NatNetVersion> {};

TEST_P(NatNetGolden, ServerInfo) {
  const nn::NatNetVersion v = GetParam();
  NatNetServerOptions o;
  o.version = v;
  o.app = nn::Sender{"legikd", {0, 1, 0, 0}, {}};
  const nn::ServerInfo info = natnet_server_info(o, 1511, false, {}, 1'000'000'000);
  Bytes want;
  header(want, nn::MessageId::ServerInfo);
  const std::size_t len = want.open(2);
  want.cstr("legikd");
  for (std::size_t i = 7; i < 256; ++i) want.u8(0);
  for (std::uint8_t x : {0, 1, 0, 0}) want.u8(x);
  for (std::uint8_t x : {v.major, v.minor, std::uint8_t{0}, std::uint8_t{0}}) want.u8(x);
  want.u64(1'000'000'000);
  want.u16(1511);
  want.u8(0);
  for (int i = 0; i < 4; ++i) want.u8(0);
  want.close(len, 2);
  ASSERT_EQ(want.bytes().size(), 4U + 279U);

  std::vector<std::byte> got;
  ASSERT_FALSE(nn::encode_message(info, v, got));
  EXPECT_EQ(got, want.bytes()) << hex_diff(got, want.bytes());
  nn::ServerInfo back;
  ASSERT_TRUE(nn::parse_server_info(want.bytes(), back).ok());
  EXPECT_EQ(back, info);
}

TEST_P(NatNetGolden, ModelDefWithTheSkeleton) {
  const nn::NatNetVersion v = GetParam();
  const bool counts = v >= k41;
  const NatNetSkeleton skeleton("legik", 1);
  const std::vector<std::string> labels{"LASI", "RASI"};
  Bytes want;
  header(want, nn::MessageId::ModelDef);
  const std::size_t len = want.open(2);
  want.i32(2);
  want.i32(0);  // marker set
  std::size_t body = counts ? want.open() : 0;
  want.cstr("legik");
  want.i32(2);
  want.cstr("LASI");
  want.cstr("RASI");
  if (counts) want.close(body);
  want.i32(2);  // skeleton
  body = counts ? want.open() : 0;
  want.cstr("legik");
  want.i32(1);
  want.i32(21);
  for (std::size_t i = 0; i < kBones.size(); ++i) {
    want.cstr(std::string("legik_") + kBones[i].name);
    want.i32(static_cast<std::int32_t>(i + 1));
    want.i32(kBones[i].parent);
    want.f32(kBones[i].x);
    want.f32(kBones[i].y);
    want.f32(kBones[i].z);
    want.i32(0);  // 3.0+: no markers (so no labels, 4.0+ no names)
  }
  if (counts) want.close(body);
  want.close(len, 2);

  std::vector<std::byte> got;
  ASSERT_FALSE(nn::encode_model_def(natnet_output_model_def("legik", labels, skeleton), v, got));
  EXPECT_EQ(got, want.bytes()) << hex_diff(got, want.bytes());
  nn::ModelDef back;
  ASSERT_TRUE(nn::parse_model_def(want.bytes(), v, back).ok());
  ASSERT_EQ(back.descriptions.size(), 2U);
  const auto& sk = std::get<nn::SkeletonDesc>(back.descriptions[1]);
  ASSERT_EQ(sk.bones.size(), 21U);
  EXPECT_EQ(sk.bones[13].name, "legik_LThigh");
  EXPECT_EQ(sk.bones[13].parent_id, 1);
  EXPECT_EQ(std::get<nn::MarkerSetDesc>(back.descriptions[0]).markers, labels);
}

// A hand-made bone frame: Hips tracked at (0.1, 0.9, 0.2) turned 90° about Y, the left knee
// bent 30°, the right leg untracked.
BoneFrame hand_bones() {
  BoneFrame f{};
  auto& hips = f[static_cast<std::size_t>(Bone::Hips)];
  hips.tracked = hips.local_tracked = true;
  hips.pos = hips.local_pos = Vec3(0.1, 0.9, 0.2);
  hips.rot = hips.local_rot = Quat(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitY()));
  const Vec3 offsets[] = {{0.1, -0.05, 0.0}, {0.0, -0.45, 0.0}, {0.0, -0.44, 0.0}, {0.0, -0.05, 0.15}};
  const Bone left[] = {Bone::LeftUpperLeg, Bone::LeftLowerLeg, Bone::LeftFoot, Bone::LeftToes};
  for (int i = 0; i < 4; ++i) {
    auto& b = f[static_cast<std::size_t>(left[i])];
    b.tracked = b.local_tracked = true;
    b.local_pos = offsets[i];
    b.local_rot = i == 1 ? Quat(Eigen::AngleAxisd(std::numbers::pi / 6, Vec3::UnitX())) : Quat::Identity();
    b.pos = Vec3(1.0 + i, 2.0, 3.0);  // global values are not used in local coordinates
  }
  return f;
}

void rigid_body(Bytes& b, std::int32_t id, const Vec3& p, const Quat& q, bool valid) {
  b.i32(id);
  for (double x : {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()}) b.f32(static_cast<float>(x));
  b.f32(0.0F);         // mean error
  b.i16(valid ? 1 : 0);  // params: tracking valid
}

TEST_P(NatNetGolden, FrameWithTheSkeleton) {
  const nn::NatNetVersion v = GetParam();
  const bool counts = v >= k41;
  const NatNetSkeleton skeleton("legik", 1);
  const std::vector<Marker> markers{{0.1, 0.2, 0.3}, Marker::missing(), {0.4, 0.5, 0.6}};
  nn::Frame frame;
  nn::marker_frame(markers, "legik", nn::AxisConversion::ZUpToYUp, frame);
  frame.skeletons.resize(1);
  const BoneFrame bones = hand_bones();
  skeleton.fill(bones, frame.skeletons[0]);
  frame.frame_number = 42;
  frame.timestamp = 1.5;
  frame.camera_mid_exposure = 100;
  frame.camera_data_received = 200;
  frame.transmit = 300;
  frame.params = nn::kFrameModelsChanged;

  Bytes want;
  header(want, nn::MessageId::FrameOfData);
  const std::size_t len = want.open(2);
  want.i32(42);
  const auto block = [&](std::int32_t n, auto&& body) {
    want.i32(n);
    const std::size_t at = counts ? want.open() : 0;
    body();
    if (counts) want.close(at);
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  block(1, [&] {  // marker sets: Z up -> Y up is (x, z, -y); a missing marker NaN (-y: -NaN)
    want.cstr("legik");
    want.i32(3);
    for (float x : {0.1F, 0.3F, -0.2F, nan, nan, -nan, 0.4F, 0.6F, -0.5F}) want.f32(x);
  });
  block(0, [] {});  // legacy markers
  block(0, [] {});  // rigid bodies
  block(1, [&] {
    want.i32(1);
    want.i32(21);
    const Quat hips_rot(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitY()));
    for (std::int32_t id = 1; id <= 21; ++id) {
      const auto& e = kBones[static_cast<std::size_t>(id - 1)];
      Vec3 p(e.x, e.y, e.z);
      Quat q = Quat::Identity();
      bool valid = true;
      if (id == 1) {
        p = Vec3(0.1, 0.9, 0.2);
        q = hips_rot;
      } else if (id == 14) {
        p = Vec3(0.1, -0.05, 0.0);
      } else if (id == 15) {
        p = Vec3(0.0, -0.45, 0.0);
        q = Quat(Eigen::AngleAxisd(std::numbers::pi / 6, Vec3::UnitX()));
      } else if (id == 16) {
        p = Vec3(0.0, -0.44, 0.0);
      } else if (id == 20) {
        p = Vec3(0.0, -0.05, 0.15);
      } else if (id >= 17 && id != 20) {  // right leg: untracked, at the origin
        p = Vec3::Zero();
        valid = false;
      }
      if (id >= 2 && id <= 13) p = Vec3(e.x, e.y, e.z).cast<double>();  // static: rest offsets
      rigid_body(want, (1 << 16) | id, p, q, valid);
    }
  });
  if (counts) block(0, [] {});  // assets (4.1+)
  block(2, [&] {
    const float pos[2][3] = {{0.1F, 0.3F, -0.2F}, {0.4F, 0.6F, -0.5F}};
    const std::int32_t index[2] = {1, 3};
    for (int i = 0; i < 2; ++i) {
      want.i32((1 << 16) | index[i]);
      for (float x : pos[i]) want.f32(x);
      want.f32(0.014F);  // size
      want.i16(0x08);    // has model
      want.f32(0.0F);    // residual
    }
  });
  block(0, [] {});  // force plates
  block(0, [] {});  // devices
  want.u32(0);      // timecode
  want.u32(0);
  want.f64(1.5);
  want.u64(100);
  want.u64(200);
  want.u64(300);
  if (counts) {
    want.u32(0);  // precision timestamp
    want.u32(0);
  }
  want.i16(nn::kFrameModelsChanged);
  want.i32(0);  // end of data
  want.close(len, 2);

  std::vector<std::byte> got;
  ASSERT_FALSE(nn::encode_frame(frame, v, got));
  EXPECT_EQ(got, want.bytes()) << hex_diff(got, want.bytes());
  nn::Frame back;
  ASSERT_TRUE(nn::parse_frame(want.bytes(), v, back).ok());
  ASSERT_EQ(back.skeletons.size(), 1U);
  ASSERT_EQ(back.skeletons[0].bones.size(), 21U);
  EXPECT_EQ(back.skeletons[0].bones[14].id, (1 << 16) | 15);
  EXPECT_TRUE(back.skeletons[0].bones[14].tracking_valid());
  EXPECT_FALSE(back.skeletons[0].bones[17].tracking_valid());
  EXPECT_EQ(back.params, nn::kFrameModelsChanged);
}

INSTANTIATE_TEST_SUITE_P(Versions, NatNetGolden, ::testing::Values(k31, k41),
                         [](const auto& p) { return "v" + std::to_string(p.param.major) +
                                                       std::to_string(p.param.minor); });

TEST(NatNetSkeleton, NamingConventionsRenameTheBones) {
  NatNetSkeleton s("Avatar", 3);
  const auto names = [&] {
    std::vector<std::string> out;
    for (const auto& b : s.description().bones) out.push_back(b.name);
    return out;
  };
  EXPECT_EQ(names()[0], "Avatar_Hip");
  EXPECT_EQ(names()[13], "Avatar_LThigh");
  EXPECT_EQ(names()[19], "Avatar_LToe");
  s.set_naming(BoneNaming::Fbx);
  EXPECT_EQ(names()[0], "Avatar_Hips");
  EXPECT_EQ(names()[1], "Avatar_Spine");
  EXPECT_EQ(names()[13], "Avatar_LeftUpLeg");
  EXPECT_EQ(names()[14], "Avatar_LeftLeg");
  EXPECT_EQ(names()[19], "Avatar_LeftToeBase");
  s.set_naming(BoneNaming::Bvh);
  EXPECT_EQ(names()[1], "Avatar_Chest");
  EXPECT_EQ(names()[2], "Avatar_Chest2");
  EXPECT_EQ(names()[13], "Avatar_LeftHip");
  EXPECT_EQ(names()[15], "Avatar_LeftAnkle");
  EXPECT_EQ(names()[20], "Avatar_RightToe");
  EXPECT_EQ(s.description().id, 3);
}

TEST(NatNetSkeleton, ParsesTheUnityPluginsCommands) {
  auto c = parse_skeleton_command("SetProperty,,Bone Naming Convention,1");
  ASSERT_TRUE(c && c->naming);
  EXPECT_EQ(*c->naming, BoneNaming::Fbx);
  c = parse_skeleton_command("SetProperty,,Skeleton Coordinates,false");
  ASSERT_TRUE(c && c->coordinates);
  EXPECT_EQ(*c->coordinates, SkeletonCoordinates::Global);
  c = parse_skeleton_command("SetProperty,, Skeleton Coordinates , true");
  ASSERT_TRUE(c && c->coordinates);
  EXPECT_EQ(*c->coordinates, SkeletonCoordinates::Local);
  EXPECT_FALSE(parse_skeleton_command("SetProperty,,Bone Naming Convention,7"));
  EXPECT_FALSE(parse_skeleton_command("SetProperty,,Something Else,1"));
  EXPECT_FALSE(parse_skeleton_command("FrameRate"));
  EXPECT_FALSE(parse_skeleton_command(""));
  EXPECT_FALSE(parse_skeleton_command(",,,,,,"));
}

// Bone model poses of a synthetic walk (thesis roles), in the bone frame (Y up).
std::vector<BoneFrame> walk_poses() {
  SynthOptions o;
  o.seconds = 1.0;
  const Trial t = make_synthetic_trial(o);
  const std::vector<std::string> roles{"origin", "knee", "heel", "toe"};
  const BoneModel model({leg_bone_joints(roles), leg_bone_joints(roles)});
  std::vector<BoneFrame> out;
  for (std::size_t k = 0; k < t.frame_count; k += 10) {
    std::array<std::vector<Vec3>, 2> joints;
    for (std::size_t side = 0; side < 2; ++side) {
      for (const char* j : {"HJC", "KJC", "AJC", "TJC"}) {
        const Marker& m = t.frame(k)[*t.find(std::string(side == 0 ? "L" : "R") + j)];
        joints[side].emplace_back(m.x, m.z, -m.y);
      }
    }
    BoneFrame f;
    model.pose({LegChainPose{joints[0], true}, LegChainPose{joints[1], true}}, f);
    out.push_back(f);
  }
  return out;
}

Vec3 vec(const nn::Vec3f& v) { return {v.x, v.y, v.z}; }
Quat quat(const nn::Quatf& q) { return Quat(q.w, q.x, q.y, q.z); }

TEST(NatNetSkeleton, GlobalCoordinatesAreTheBoneModelsPoses) {
  NatNetSkeleton s("legik", 1);
  s.set_coordinates(SkeletonCoordinates::Global);
  for (const BoneFrame& f : walk_poses()) {
    nn::SkeletonData data;
    s.fill(f, data);
    ASSERT_EQ(data.bones.size(), kHumanoidBones);
    for (std::size_t i = 0; i < kHumanoidBones; ++i) {
      const auto leg = humanoid_bones()[i].leg;
      if (!leg) continue;
      const BonePose& p = f[static_cast<std::size_t>(*leg)];
      ASSERT_TRUE(p.tracked);
      EXPECT_TRUE(data.bones[i].tracking_valid());
      EXPECT_LT((vec(data.bones[i].pos) - p.pos).norm(), 1e-6) << i;
      EXPECT_LT(quat(data.bones[i].quat).angularDistance(p.rot), 1e-6) << i;
    }
  }
}

TEST(NatNetSkeleton, LocalChainRebuildsTheGlobalOne) {
  NatNetSkeleton local("legik", 1);
  NatNetSkeleton global("legik", 1);
  global.set_coordinates(SkeletonCoordinates::Global);
  double worst = 0.0;
  for (const BoneFrame& f : walk_poses()) {
    EXPECT_FALSE(local.rest_learned() && local.learn_rest(f));  // learnt once
    local.learn_rest(f);
    global.learn_rest(f);
    nn::SkeletonData l, g;
    local.fill(f, l);
    global.fill(f, g);
    std::array<Vec3, kHumanoidBones> pos{};
    std::array<Quat, kHumanoidBones> rot{};
    for (std::size_t i = 0; i < kHumanoidBones; ++i) {
      const std::int32_t parent = humanoid_bones()[i].parent_id;
      const Vec3 p = vec(l.bones[i].pos);
      const Quat q = quat(l.bones[i].quat).normalized();
      if (parent == 0) {
        pos[i] = p;
        rot[i] = q;
      } else {
        const auto j = static_cast<std::size_t>(parent - 1);
        pos[i] = pos[j] + rot[j] * p;
        rot[i] = rot[j] * q;
      }
      worst = std::max(worst, (pos[i] - vec(g.bones[i].pos)).norm());
      EXPECT_LT(rot[i].angularDistance(quat(g.bones[i].quat)), 1e-5) << i;
    }
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_TRUE(local.rest_learned());
}

TEST(NatNetSkeleton, UntrackedBonesClearTheValidBit) {
  NatNetSkeleton s("legik", 1);
  BoneFrame f{};  // nothing tracked (a calibrating frame)
  nn::SkeletonData data;
  s.fill(f, data);
  for (const auto& b : data.bones) EXPECT_FALSE(b.tracking_valid()) << b.id;
  EXPECT_FALSE(s.learn_rest(f));
}

TEST(NatNetSkeleton, RestOffsetsComeFromTheFirstTrackedFrame) {
  NatNetSkeleton s("legik", 1);
  const BoneFrame f = walk_poses().front();
  ASSERT_TRUE(s.learn_rest(f));
  const auto& o = s.rest_offsets();
  EXPECT_LT((o[14] - f[static_cast<std::size_t>(Bone::LeftLowerLeg)].local_pos).norm(), 1e-12);
  EXPECT_NEAR(o[0].y(), -(o[13].y() + o[14].y() + o[15].y()) + 0.08, 1e-12);  // Hip: its height
  EXPECT_FALSE(s.learn_rest(f));
}

}  // namespace
}  // namespace legik::server
