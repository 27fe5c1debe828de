#include "server/udp_publisher.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/server/stream_fixture.hpp"
#include "tests/server/udp_receive.hpp"

namespace legik::server {
namespace {

struct UdpTest : ::testing::Test {
  asio::io_context io;
  Metrics metrics;
  udp::socket rx{io, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0)};

  std::vector<std::string> receive_all() { return test::receive_all(rx); }
};

TEST_F(UdpTest, OneCompactDatagramPerFramePerDestination) {
  const StreamInfo info = test::two_chain_stream();
  UdpPublisher pub(io, info, metrics, {rx.local_endpoint(), rx.local_endpoint()});
  pub.publish(test::sample_frame(5));
  const auto got = receive_all();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], got[1]);
  EXPECT_LE(got[0].size(), kMaxDatagram);
  EXPECT_EQ(got[0].find(": "), std::string::npos);
  const auto j = nlohmann::json::parse(got[0]);
  EXPECT_EQ(j["op"], "frame");
  EXPECT_EQ(j["seq"], 5);
  EXPECT_EQ(j["chains"].size(), 2u);
  EXPECT_EQ(metrics.counters.udp_datagrams, 2u);
}

// Security default: with loopback destinations nothing is bound beyond 127.0.0.1.
TEST_F(UdpTest, SendsFromLoopbackOnlyToLoopbackDestinations) {
  const StreamInfo info = test::two_chain_stream();
  UdpPublisher pub(io, info, metrics, {rx.local_endpoint()});
  pub.publish(test::sample_frame(1));
  EXPECT_EQ(pub.local_endpoint().address().to_string(), "127.0.0.1");
  EXPECT_NE(pub.local_endpoint().port(), 0);
  ASSERT_EQ(receive_all().size(), 1u);
}

TEST_F(UdpTest, ALargeFrameIsSplitPerChainWithTheSameSeq) {
  StreamInfo info = test::two_chain_stream();
  FrameRecord frame = test::sample_frame(9);
  // Eight chains of eight joints with long names: well over 1400 bytes as one message.
  info.chains.resize(8, info.chains[0]);
  frame.chains.resize(8, frame.chains[0]);
  for (std::size_t c = 0; c < 8; ++c) {
    info.chains[c].name = "chain_" + std::to_string(c);
    info.chains[c].joints.clear();
    for (std::size_t j = 0; j < 8; ++j) info.chains[c].joints.push_back("a_rather_long_joint_name_" + std::to_string(j));
    frame.chains[c].joint_count = 8;
  }
  UdpPublisher pub(io, info, metrics, {rx.local_endpoint()});
  pub.publish(frame);
  const auto got = receive_all();
  ASSERT_EQ(got.size(), 8u);
  for (std::size_t c = 0; c < 8; ++c) {
    const auto j = nlohmann::json::parse(got[c]);
    EXPECT_EQ(j["seq"], 9);
    ASSERT_EQ(j["chains"].size(), 1u);
    EXPECT_EQ(j["chains"][0]["name"], "chain_" + std::to_string(c));
    EXPECT_EQ(j["chains"][0]["joints"].size(), 8u);
  }
}

TEST(UdpDestination, ParsesHostPortAndNamesBadOnes) {
  EXPECT_EQ(parse_udp_destination("127.0.0.1:9000").port(), 9000);
  EXPECT_EQ(parse_udp_destination("localhost:9001").address().to_string(), "127.0.0.1");
  const auto message = [](const std::string& s) {
    try {
      (void)parse_udp_destination(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("127.0.0.1"), "UDP destination '127.0.0.1' must be HOST:PORT");
  EXPECT_EQ(message("127.0.0.1:0"), "UDP destination '127.0.0.1:0': port must be 1..65535");
  EXPECT_EQ(message("nowhere:9000"), "UDP destination 'nowhere:9000': 'nowhere' is not an IPv4 address");
}

}  // namespace
}  // namespace legik::server
