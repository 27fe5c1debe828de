#include "server/subscription.hpp"

#include <gtest/gtest.h>

#include "tests/server/stream_fixture.hpp"

namespace legik::server {
namespace {

std::string parse_error(std::string_view text, const StreamInfo& info) {
  std::string error;
  const auto sub = parse_subscribe(text, info, error);
  EXPECT_FALSE(sub) << text;
  return error;
}

TEST(Subscription, DefaultSendsEverythingAtTheSourceRate) {
  const StreamInfo info = test::two_chain_stream(120.0);
  const Subscription s = default_subscription(info);
  EXPECT_TRUE(s.wants_chain(0));
  EXPECT_TRUE(s.wants_chain(1));
  EXPECT_TRUE(s.wants_joint(1, 3));
  EXPECT_TRUE(s.has(JointField::Pos) && s.has(JointField::Measured) && s.has(JointField::ErrM));
  EXPECT_EQ(s.divisor, 1u);
  EXPECT_DOUBLE_EQ(s.rate_hz, 120.0);
  EXPECT_FALSE(s.stats);
  std::string error;
  EXPECT_EQ(parse_subscribe(R"({"op":"subscribe"})", info, error), s);
}

TEST(Subscription, RateBecomesAnIntegerDivisorOfTheSourceRate) {
  EXPECT_EQ(rate_divisor(120.0, 60.0), 2u);
  EXPECT_EQ(rate_divisor(120.0, 120.0), 1u);
  EXPECT_EQ(rate_divisor(120.0, 500.0), 1u);   // faster than the source: every frame
  EXPECT_EQ(rate_divisor(120.0, 50.0), 3u);    // 40 Hz: never above what was asked
  EXPECT_EQ(rate_divisor(360.0, 30.0), 12u);
  EXPECT_EQ(rate_divisor(1000.0, 0.5), 2000u);
  EXPECT_EQ(rate_divisor(100.0, 100.0 / 3.0), 3u);  // exact thirds are not rounded up to 4
}

TEST(Subscription, DecimationKeepsEveryNthSeq) {
  const StreamInfo info = test::two_chain_stream(120.0);
  std::string error;
  const auto s = parse_subscribe(R"({"op":"subscribe","rate_hz":30})", info, error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(s->divisor, 4u);
  EXPECT_DOUBLE_EQ(s->rate_hz, 30.0);
  int sent = 0;
  for (std::uint64_t seq = 0; seq < 120; ++seq) sent += s->wants_seq(seq) ? 1 : 0;
  EXPECT_EQ(sent, 30);
  EXPECT_TRUE(s->wants_seq(0));
  EXPECT_FALSE(s->wants_seq(1));
  EXPECT_TRUE(s->wants_seq(4));
}

TEST(Subscription, JointsMatchByLabelOrByChainDotJoint) {
  const StreamInfo info = test::two_chain_stream();
  std::string error;
  const auto s = parse_subscribe(R"({"joints":["LKNE","right.RTOE"],"stats":true})", info, error);
  ASSERT_TRUE(s) << error;
  EXPECT_TRUE(s->wants_joint(0, 1));
  EXPECT_FALSE(s->wants_joint(0, 0));
  EXPECT_TRUE(s->wants_joint(1, 3));
  EXPECT_FALSE(s->wants_joint(1, 1));
  EXPECT_TRUE(s->stats);
}

TEST(Subscription, BadRequestsNameWhatIsWrong) {
  const StreamInfo info = test::two_chain_stream();
  EXPECT_EQ(parse_error(R"({"chains":["middle"]})", info), "unknown chain 'middle' in 'chains'");
  EXPECT_EQ(parse_error(R"({"joints":["XKNE"]})", info), "unknown joint 'XKNE' in 'joints'");
  EXPECT_EQ(parse_error(R"({"fields":["pos","quat"]})", info),
            "unknown field 'quat' in 'fields' (expected pos, measured, err_m, quat_xyzw)");
  EXPECT_EQ(parse_error(R"({"rate_hz":0})", info), "'rate_hz' must be > 0, got 0");
  EXPECT_EQ(parse_error(R"({"rate_hz":"fast"})", info), "'rate_hz' must be a number");
  EXPECT_EQ(parse_error(R"({"chains":"left"})", info), "'chains' must be an array of strings");
  EXPECT_EQ(parse_error(R"({"stats":1})", info), "'stats' must be true or false");
  EXPECT_EQ(parse_error(R"({"rates":5})", info),
            "unknown key 'rates' in subscribe (expected chains, subjects, joints, fields, rate_hz, stats)");
  EXPECT_EQ(parse_error(R"({"chains":[)", info), "malformed JSON");
  EXPECT_EQ(parse_error(R"([1,2])", info), "a message must be a JSON object");
}

TEST(Subscription, SameContentIgnoresRateAndStats) {
  const StreamInfo info = test::two_chain_stream(120.0);
  std::string error;
  const auto a = parse_subscribe(R"({"rate_hz":30,"stats":true})", info, error);
  const auto b = default_subscription(info);
  const auto c = parse_subscribe(R"({"fields":["pos"]})", info, error);
  ASSERT_TRUE(a && c);
  EXPECT_TRUE(a->same_content(b));
  EXPECT_FALSE(c->same_content(b));
}

}  // namespace
}  // namespace legik::server
