// The captured Motive 2.1 session (NatNet 3.0): every datagram of the pcap decodes strictly.
#include "protocol/natnet_parser.hpp"

#include <gtest/gtest.h>

#include "tests/support/byte_files.hpp"
#include "tests/support/test_data.hpp"

namespace legik::natnet {
namespace {

TEST(NatNetStream, All518CapturedFramesDecodeStrictlyWithConsecutiveNumbers) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto packets =
      test::read_payload_tsv(data / "natnet/python_natnet/raw/traffic_udp_payloads.tsv");
  ASSERT_EQ(packets.size(), 550U);
  Frame frame;
  int frames = 0;
  std::int32_t previous = 0;
  for (const auto& p : packets) {
    PacketHeader header;
    ASSERT_FALSE(parse_header(p.payload, header)) << "pcap frame " << p.pcap_frame;
    if (header.id != static_cast<std::uint16_t>(MessageId::FrameOfData)) continue;
    const ParseResult r = parse_frame(p.payload, {3, 0}, frame, ParseMode::Strict);
    ASSERT_TRUE(r.ok()) << "pcap frame " << p.pcap_frame << ": " << r.error.message();
    ASSERT_EQ(r.consumed + 4, p.payload.size());
    if (frames > 0) {
      EXPECT_EQ(frame.frame_number, previous + 1) << "pcap frame " << p.pcap_frame;
    } else {
      EXPECT_EQ(frame.frame_number, 162734);
    }
    EXPECT_EQ(frame.rigid_bodies.size(), 1U);
    EXPECT_EQ(frame.labeled_markers.size(), 6U);
    EXPECT_EQ(frame.other_markers.size(), 5U);
    previous = frame.frame_number;
    ++frames;
  }
  EXPECT_EQ(frames, 518);
  EXPECT_EQ(previous, 163251);
  EXPECT_NEAR(frame.timestamp, 1360.425, 1e-3);
  EXPECT_EQ(frame.transmit, 1416512020673U);
}

TEST(NatNetStream, EveryOtherCapturedDatagramIsAKnownMessage) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto packets =
      test::read_payload_tsv(data / "natnet/python_natnet/raw/traffic_udp_payloads.tsv");
  int others = 0;
  for (const auto& p : packets) {
    Message m;
    const ParseResult r = parse_message(p.payload, {3, 0}, m, ParseMode::Strict);
    ASSERT_TRUE(r.ok()) << "pcap frame " << p.pcap_frame << ": " << r.error.message();
    if (!std::holds_alternative<Frame>(m)) ++others;
  }
  EXPECT_EQ(others, 32);
}

}  // namespace
}  // namespace legik::natnet
