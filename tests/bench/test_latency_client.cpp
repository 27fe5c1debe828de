// The bench clients' wire parsers (tests/bench/latency_client.cpp): what bench_latency and
// bench_nats count as a frame, and what they refuse.
#include <gtest/gtest.h>

#include <string>

#include "tests/bench/latency_client.hpp"

namespace {

using legik::bench::NatsMessage;
using legik::bench::parse_nats_message;

TEST(NatsParser, MessageWithAndWithoutReplyAndTheControlLines) {
  const std::string stream = "MSG legik.h.s.frame 1 5\r\nhello\r\nMSG a.b 7 _INBOX.x 2\r\nhi\r\nPING\r\n-ERR 'Slow Consumer'\r\n";
  std::string_view rest(stream);
  NatsMessage m;
  ASSERT_EQ(parse_nats_message(rest, 1024, m), 1);
  EXPECT_EQ(m.kind, NatsMessage::Kind::msg);
  EXPECT_EQ(m.payload, "hello");
  rest.remove_prefix(m.size);
  ASSERT_EQ(parse_nats_message(rest, 1024, m), 1);
  EXPECT_EQ(m.kind, NatsMessage::Kind::msg);
  EXPECT_EQ(m.payload, "hi");
  rest.remove_prefix(m.size);
  ASSERT_EQ(parse_nats_message(rest, 1024, m), 1);
  EXPECT_EQ(m.kind, NatsMessage::Kind::ping);
  rest.remove_prefix(m.size);
  ASSERT_EQ(parse_nats_message(rest, 1024, m), 1);
  EXPECT_EQ(m.kind, NatsMessage::Kind::err);
  EXPECT_EQ(m.payload, "'Slow Consumer'");
  rest.remove_prefix(m.size);
  EXPECT_TRUE(rest.empty());
}

TEST(NatsParser, WaitsForTheWholePayload) {
  NatsMessage m;
  EXPECT_EQ(parse_nats_message("MSG s 1 5\r\nhel", 1024, m), 0);
  EXPECT_EQ(parse_nats_message("MSG s 1 5\r\nhello", 1024, m), 0);  // the trailing CRLF too
  EXPECT_EQ(parse_nats_message("MSG s 1", 1024, m), 0);
}

TEST(NatsParser, RefusesMalformedOrOversizedMessages) {
  NatsMessage m;
  EXPECT_EQ(parse_nats_message("MSG s 1 x\r\n", 1024, m), -1);
  EXPECT_EQ(parse_nats_message("MSG s\r\n", 1024, m), -1) << "no size";
  EXPECT_EQ(parse_nats_message("MSG s 1 5\r\nhelloXX", 1024, m), -1) << "no CRLF after the payload";
  EXPECT_EQ(parse_nats_message("MSG s 1 2000\r\n", 1024, m), -1) << "over max_payload";
  EXPECT_EQ(parse_nats_message(std::string(5000, 'a'), 1024, m), -1) << "a line that never ends";
}

TEST(WsParser, UnmaskedTextFrameAndRefusals) {
  legik::bench::WsFrame f;
  const std::string frame = std::string("\x81\x03", 2) + "abc";
  ASSERT_EQ(legik::bench::parse_ws_frame(frame, 1024, f), 1);
  EXPECT_EQ(f.opcode, 1);
  EXPECT_EQ(f.payload, "abc");
  EXPECT_EQ(f.size, 5U);
  EXPECT_EQ(legik::bench::parse_ws_frame(frame.substr(0, 4), 1024, f), 0);
  EXPECT_EQ(legik::bench::parse_ws_frame(std::string("\x81\x83", 2) + "mask", 1024, f), -1) << "masked";
}

TEST(FrameFields, ReadsTheStageTimesOfAFrame) {
  legik::bench::FrameFields f;
  EXPECT_TRUE(legik::bench::parse_frame_fields(
      R"({"op":"frame","seq":7,"source_frame":12,"t":{"rx_ns":100,"pub_ns":250}})", f));
  EXPECT_EQ(f.seq, 7U);
  EXPECT_EQ(f.pub_ns - f.rx_ns, 150);
  EXPECT_FALSE(legik::bench::parse_frame_fields(R"({"op":"hello","seq":1})", f));
}

}  // namespace
