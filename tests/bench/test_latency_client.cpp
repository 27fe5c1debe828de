// The bench clients' wire parsers (tests/bench/latency_client.cpp): what bench_latency and
// bench_nats count as a frame, and what they refuse.
#include <gtest/gtest.h>

#include <string>

#include "tests/bench/latency_client.hpp"
#include "tests/bench/legikd_process.hpp"
#include "server/metrics.hpp"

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

TEST(MetricsHistogram, QuantilesAndShareOfTheFramesBetweenTwoReadsOfLegikdsMetrics) {
  legik::server::Metrics m;
  for (int i = 0; i < 50; ++i) m.first_send_us.record(4.0);  // bucket (3, 5]
  const auto before =
      legik::bench::parse_histogram(legik::server::prometheus_text(m, {}), "legik_first_send_seconds");
  ASSERT_EQ(before.bounds_us.size(), legik::server::LatencyHistogram::kBuckets);
  EXPECT_DOUBLE_EQ(before.cumulative.back(), 50.0);
  for (int i = 0; i < 98; ++i) m.first_send_us.record(12.0);  // (10, 15]
  m.first_send_us.record(25.0);                               // (20, 30]
  m.first_send_us.record(40.0);                               // (30, 50]
  const auto after =
      legik::bench::parse_histogram(legik::server::prometheus_text(m, {}), "legik_first_send_seconds");
  // Only the 100 frames recorded between the two reads count.
  const double p50 = legik::bench::histogram_quantile(before, after, 0.50);
  EXPECT_GT(p50, 10.0);
  EXPECT_LE(p50, 15.0);
  const double p99 = legik::bench::histogram_quantile(before, after, 0.99);
  EXPECT_GT(p99, 20.0);
  EXPECT_LE(p99, 30.0);
  EXPECT_DOUBLE_EQ(legik::bench::histogram_share_under(before, after, 30.0), 0.99);
  EXPECT_DOUBLE_EQ(legik::bench::histogram_share_under(before, after, 15.0), 0.98);
  EXPECT_EQ(legik::bench::histogram_quantile(after, after, 0.5), 0.0);  // nothing in between
  EXPECT_TRUE(legik::bench::parse_histogram("garbage", "legik_first_send_seconds").cumulative.empty());
}
