// The VMC publisher: Unity axes, one bundle per frame (<= 1500 bytes) or plain messages, rate
// divisors, untracked bones left out, a refusing target counted, no allocation per frame; with
// several subjects each target sends its own subject's legs (one that appears later included).

#include "server/vmc_publisher.hpp"

#include <bit>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/config_error.hpp"
#include "server/output_axes.hpp"
#include "tests/server/udp_receive.hpp"
#include "tests/server/walk_frames.hpp"
#include "tests/support/alloc_guard.hpp"

namespace legik::server {
namespace {

using test::leg_chains;
using test::walk_frame;

struct VmcTest : ::testing::Test {
  asio::io_context io;
  Metrics metrics;
  udp::socket rx{io, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0)};
  const Mat3 z_up_to_y_up = up_rotation(UpAxis::Z, UpAxis::Y);

  VmcTarget target(bool bundle = true, std::uint64_t every = 1) const {
    VmcTarget t;
    t.to = rx.local_endpoint();
    t.bundle = bundle;
    t.every = every;
    return t;
  }

  std::vector<std::string> receive_all() { return test::receive_all(rx); }

  //! Allocations made by publishing `f` once more (after a first publish settled the shapes).
  static std::size_t allocations_of_publish(VmcPublisher& pub, const FrameRecord& f) {
    pub.publish(f);
    const test::AllocGuard guard;
    pub.publish(f);
    return guard.count();
  }
};

const std::vector<std::string> kLegBones{"Hips", "LeftUpperLeg", "LeftLowerLeg", "LeftFoot", "LeftToes",
                                         "RightUpperLeg", "RightLowerLeg", "RightFoot", "RightToes"};

// OSC strings are NUL-terminated: look for the name with its terminator.
bool has_string(const std::string& packet, const std::string& s) {
  return packet.find(s + '\0') != std::string::npos;
}

// The n-th float after a bone's name in an OSC message (0 = position x).
float bone_float(const std::string& packet, const std::string& name, std::size_t n) {
  const std::size_t at = packet.find(name + '\0');
  const std::size_t f = at + (name.size() / 4 + 1) * 4 + 4 * n;
  std::uint32_t u = 0;
  for (int i = 0; i < 4; ++i) u = (u << 8) | static_cast<unsigned char>(packet[f + static_cast<std::size_t>(i)]);
  return std::bit_cast<float>(u);
}

TEST(VmcAxes, UnityConversionIsTheMirrorOfX) {
  const Quat q = Quat(Eigen::AngleAxisd(0.7, Vec3(0.3, -0.5, 0.8).normalized())).normalized();
  const Vec3 v(0.2, -1.3, 0.4);
  EXPECT_TRUE(to_unity(Vec3(q * v)).isApprox(to_unity(q) * to_unity(v), 1e-12));
  EXPECT_TRUE(to_unity(Vec3(1, 2, 3)).isApprox(Vec3(-1, 2, 3)));
  const Quat u = to_unity(Quat(0.5, 0.1, 0.2, 0.3));
  EXPECT_DOUBLE_EQ(u.w(), 0.5);
  EXPECT_DOUBLE_EQ(u.x(), 0.1);
  EXPECT_DOUBLE_EQ(u.y(), -0.2);
  EXPECT_DOUBLE_EQ(u.z(), -0.3);
}

TEST_F(VmcTest, OneBundlePerFrameWithEveryTrackedBone) {
  VmcPublisher pub(io, metrics, leg_chains(), z_up_to_y_up, {target()});
  pub.publish(walk_frame(0));
  const auto got = receive_all();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_LE(got[0].size(), kVmcMaxPacket);
  EXPECT_EQ(got[0].substr(0, 8), std::string("#bundle\0", 8));
  for (const std::string a : {"/VMC/Ext/Root/Pos", "/VMC/Ext/Bone/Pos", "/VMC/Ext/OK", "/VMC/Ext/T", "root"}) {
    EXPECT_TRUE(has_string(got[0], a)) << a;
  }
  for (const std::string& b : kLegBones) EXPECT_TRUE(has_string(got[0], b)) << b;
  EXPECT_EQ(metrics.counters.vmc_packets, 1u);
  EXPECT_EQ(pub.local_endpoint(0).address().to_string(), "127.0.0.1");
}

TEST_F(VmcTest, PlainMessagesAreOneDatagramEach) {
  VmcPublisher pub(io, metrics, leg_chains(), z_up_to_y_up, {target(false)});
  pub.publish(walk_frame(0));
  const auto got = receive_all();
  ASSERT_EQ(got.size(), 1u + 9u + 2u);  // root, nine bones, OK, T
  for (const std::string& m : got) EXPECT_EQ(m.substr(0, 9), "/VMC/Ext/");
  EXPECT_TRUE(has_string(got.front(), "/VMC/Ext/Root/Pos"));
  EXPECT_TRUE(has_string(got.back(), "/VMC/Ext/T"));
  EXPECT_EQ(metrics.counters.vmc_packets, 12u);
}

TEST_F(VmcTest, RateDivisorSendsEveryNthFrame) {
  VmcPublisher pub(io, metrics, leg_chains(), z_up_to_y_up, {target(true, 3)});
  for (std::uint64_t s = 0; s < 7; ++s) pub.publish(walk_frame(s));
  EXPECT_EQ(receive_all().size(), 3u);  // seq 0, 3, 6
  std::vector<VmcTargetConfig> config(1);
  config[0].target = "127.0.0.1:39539";
  config[0].rate_hz = 40.0;
  EXPECT_EQ(vmc_targets(config, 120.0).at(0).every, 3u);
  config[0].rate_hz = 50.0;
  EXPECT_THROW((void)vmc_targets(config, 120.0), std::invalid_argument);
  config[0].rate_hz = 240.0;
  EXPECT_THROW((void)vmc_targets(config, 120.0), std::invalid_argument);
  config[0].rate_hz = 0.0;
  config[0].target = "localhost";
  const auto t = vmc_targets(config, 120.0).at(0);
  EXPECT_EQ(t.every, 1u);
  EXPECT_EQ(t.to.port(), kVmcDefaultPort);
  EXPECT_EQ(t.to.address().to_string(), "127.0.0.1");
}

TEST_F(VmcTest, UntrackedBonesAreNotSent) {
  VmcPublisher pub(io, metrics, leg_chains(), z_up_to_y_up, {target()});
  FrameRecord f = walk_frame(0);
  f.chains[1].status = SolveStatus::InvalidInput;
  pub.publish(f);
  const auto got = receive_all();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_FALSE(has_string(got[0], "Hips"));
  EXPECT_FALSE(has_string(got[0], "LeftUpperLeg"));  // its parent is untracked
  EXPECT_TRUE(has_string(got[0], "LeftLowerLeg"));
  for (const char* b : {"RightUpperLeg", "RightLowerLeg", "RightFoot", "RightToes"}) EXPECT_FALSE(has_string(got[0], b));
  EXPECT_TRUE(has_string(got[0], "/VMC/Ext/OK"));
}

TEST_F(VmcTest, ScaleMultipliesPositions) {
  VmcTarget scaled = target();
  scaled.scale = 2.0;
  VmcPublisher one(io, metrics, leg_chains(), z_up_to_y_up, {target(false)});
  VmcPublisher two(io, metrics, leg_chains(), z_up_to_y_up, {scaled});
  one.publish(walk_frame(4));
  const auto plain = receive_all();
  two.publish(walk_frame(4));
  const auto bundle = receive_all();
  ASSERT_EQ(bundle.size(), 1u);
  // The Hips message's position y (its height).
  ASSERT_GE(plain.size(), 2u);
  const float x1 = bone_float(plain[1], "Hips", 1);
  const float x2 = bone_float(bundle[0], "Hips", 1);
  EXPECT_GT(x1, 0.5f);
  EXPECT_FLOAT_EQ(x2, 2.0f * x1);
}

TEST_F(VmcTest, ARefusingTargetIsCountedNotFatal) {
  udp::endpoint closed;
  {
    udp::socket probe(io, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0));
    closed = probe.local_endpoint();
  }  // nothing listens there now: the kernel answers with ICMP port unreachable
  VmcTarget refused = target();
  refused.to = closed;
  VmcPublisher pub(io, metrics, leg_chains(), z_up_to_y_up, {refused, target()});
  for (std::uint64_t s = 0; s < 5; ++s) pub.publish(walk_frame(s));
  EXPECT_GE(metrics.counters.vmc_errors, 1u);
  EXPECT_EQ(receive_all().size(), 5u);  // the other target gets every frame
}

TEST_F(VmcTest, PublishDoesNotAllocate) {
  VmcPublisher pub(io, metrics, leg_chains(), z_up_to_y_up, {target(), target(false)});
  EXPECT_EQ(allocations_of_publish(pub, walk_frame(2)), 0u);
  EXPECT_EQ(receive_all().size(), 2u * 13u);
}

TEST_F(VmcTest, EachTargetSendsItsOwnSubject) {
  VmcTarget b = target();
  b.subject = "B";
  // Target 0 names no subject (the first: A), target 1 names B.
  VmcPublisher pub(io, metrics, test::two_subject_chains(), z_up_to_y_up, {target(), b});
  EXPECT_EQ(pub.target_subject(0), 0u);
  EXPECT_EQ(pub.target_subject(1), 1u);
  // B walks 2 m further along the source's +x: the Hips' Unity x (-x) is 2 m less.
  pub.publish(test::two_subject_frame(3, Vec3(2.0, 0.0, 0.0)));
  const auto got = receive_all();
  ASSERT_EQ(got.size(), 2u);
  for (const std::string& packet : got) {
    for (const std::string& bone : kLegBones) EXPECT_TRUE(has_string(packet, bone)) << bone;
  }
  EXPECT_NEAR(bone_float(got[1], "Hips", 0) - bone_float(got[0], "Hips", 0), -2.0f, 1e-4f);
  EXPECT_NEAR(bone_float(got[1], "Hips", 1), bone_float(got[0], "Hips", 1), 1e-5f);
  // B not solved: its target sends no bones, A's still all of them.
  FrameRecord f = test::two_subject_frame(4, Vec3(2.0, 0.0, 0.0));
  f.chains[2].status = f.chains[3].status = SolveStatus::InvalidInput;
  pub.publish(f);
  const auto next = receive_all();
  ASSERT_EQ(next.size(), 2u);
  EXPECT_TRUE(has_string(next[0], "Hips"));
  EXPECT_FALSE(has_string(next[1], "Hips"));
  EXPECT_FALSE(has_string(next[1], "LeftLowerLeg"));
  EXPECT_TRUE(has_string(next[1], "/VMC/Ext/OK"));
}

TEST_F(VmcTest, AnUnknownSubjectIsAConfigErrorWhenTheSubjectsAreFixed) {
  VmcTarget c = target();
  c.subject = "C";
  try {
    VmcPublisher pub(io, metrics, test::two_subject_chains(), z_up_to_y_up, {target(), c});
    ADD_FAILURE() << "no error for subject C";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "/outputs/vmc/1/subject: \"C\": the stream has no such subject (subjects: A, B)");
  }
}

TEST_F(VmcTest, ASubjectThatAppearsLaterIsSentFromThen) {
  VmcTarget b = target();
  b.subject = "B";
  std::vector<ChainInfo> a_only = test::two_subject_chains();
  a_only.resize(2);
  VmcPublisher pub(io, metrics, a_only, z_up_to_y_up, {b}, true);
  EXPECT_EQ(pub.target_subject(0), VmcPublisher::kNoSubject);
  FrameRecord a_frame = test::walk_frame(0);
  pub.publish(a_frame);
  EXPECT_TRUE(receive_all().empty());
  EXPECT_EQ(metrics.counters.vmc_packets, 0u);
  StreamInfo info;
  info.chains = test::two_subject_chains();
  pub.on_stream_changed(info);
  EXPECT_EQ(pub.target_subject(0), 1u);
  pub.publish(test::two_subject_frame(1, Vec3(0.0, 1.0, 0.0)));
  const auto got = receive_all();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(has_string(got[0], "RightFoot"));
  // Without the option the same target is a start-up error.
  EXPECT_THROW({ VmcPublisher p(io, metrics, a_only, z_up_to_y_up, {b}); }, ConfigError);
}

TEST_F(VmcTest, PublishingTwoSubjectsDoesNotAllocate) {
  VmcTarget b = target(false);
  b.subject = "B";
  VmcPublisher pub(io, metrics, test::two_subject_chains(), z_up_to_y_up, {target(), b});
  EXPECT_EQ(allocations_of_publish(pub, test::two_subject_frame(2, Vec3(1.0, 0.0, 0.0))), 0u);
  EXPECT_EQ(receive_all().size(), 2u * (1u + 12u));
}

TEST(VmcChains, NeedTwoLegsWithAKnee) {
  asio::io_context io;
  Metrics metrics;
  std::vector<ChainInfo> one(1);
  one[0].roles = {"origin", "knee", "heel", "toe"};
  EXPECT_THROW({ VmcPublisher p(io, metrics, one, Mat3::Identity(), {}); }, std::invalid_argument);
}

}  // namespace
}  // namespace legik::server
