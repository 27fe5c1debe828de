// The VMC publisher: Unity axes, one bundle per frame (<= 1500 bytes) or plain messages, rate
// divisors, untracked bones left out, a refusing target counted, no allocation per frame.

#include "server/vmc_publisher.hpp"

#include <bit>
#include <string>
#include <vector>

#include <gtest/gtest.h>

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
};

const std::vector<std::string> kLegBones{"Hips", "LeftUpperLeg", "LeftLowerLeg", "LeftFoot", "LeftToes",
                                         "RightUpperLeg", "RightLowerLeg", "RightFoot", "RightToes"};

// OSC strings are NUL-terminated: look for the name with its terminator.
bool has_string(const std::string& packet, const std::string& s) {
  return packet.find(s + '\0') != std::string::npos;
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
  // The Hips message's position y (its height): the float after the name and x.
  const auto height = [](const std::string& packet, const std::string& name) {
    const std::size_t at = packet.find(name + '\0');
    const std::size_t f = at + (name.size() / 4 + 1) * 4 + 4;
    std::uint32_t u = 0;
    for (int i = 0; i < 4; ++i) u = (u << 8) | static_cast<unsigned char>(packet[f + static_cast<std::size_t>(i)]);
    return std::bit_cast<float>(u);
  };
  ASSERT_GE(plain.size(), 2u);
  const float x1 = height(plain[1], "Hips");
  const float x2 = height(bundle[0], "Hips");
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
  const FrameRecord f = walk_frame(2);
  pub.publish(f);
  std::size_t count = 0;
  {
    const test::AllocGuard guard;
    pub.publish(f);
    count = guard.count();
  }
  EXPECT_EQ(count, 0u);
  EXPECT_EQ(receive_all().size(), 2u * 13u);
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
