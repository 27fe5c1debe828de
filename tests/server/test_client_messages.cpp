#include "server/client_messages.hpp"

#include <stdexcept>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/server/stream_fixture.hpp"

namespace legik::server {
namespace {

class FakeControl final : public SourceControl {
 public:
  std::optional<std::string> control(std::string_view op, const nlohmann::json& msg) override {
    if (op == "pause") return std::string(R"({"op":"replay","state":"paused"})");
    if (op == "speed") {
      if (!msg.contains("speed")) throw std::invalid_argument("'speed' must be a number");
      return std::string(R"({"op":"replay"})");
    }
    return std::nullopt;
  }
};

class FakeAlgorithms final : public AlgorithmControl {
 public:
  [[nodiscard]] std::string algorithms() const override { return R"({"op":"algorithms"})"; }
  std::string set_algorithm(const nlohmann::json& msg) override {
    if (msg.value("algorithm", "") != "ccd") throw std::invalid_argument("unknown algorithm");
    ++switches;
    return R"({"op":"algorithms","switched":true})";
  }
  int switches = 0;
};

nlohmann::json reply_of(std::string_view text, SourceControl* control, Subscription& sub,
                        ClientReply* out = nullptr, AlgorithmControl* algorithms = nullptr) {
  const StreamInfo info = test::two_chain_stream();
  ClientReply r = handle_client_message(text, info, control, sub, algorithms);
  if (out) *out = r;
  return nlohmann::json::parse(r.text);
}

TEST(ClientMessages, SubscribeReplacesTheSubscription) {
  Subscription sub;
  ClientReply r;
  const auto j = reply_of(R"({"op":"subscribe","chains":["left"]})", nullptr, sub, &r);
  EXPECT_EQ(j["op"], "subscribed");
  EXPECT_TRUE(r.subscribed);
  EXPECT_FALSE(sub.wants_chain(1));
}

TEST(ClientMessages, ABadSubscribeKeepsTheOldOne) {
  Subscription sub;
  const auto j = reply_of(R"({"op":"subscribe","chains":["nope"]})", nullptr, sub);
  EXPECT_EQ(j["op"], "error");
  EXPECT_EQ(j["code"], "bad_request");
  EXPECT_TRUE(sub.wants_chain(1));
}

TEST(ClientMessages, MalformedAndUnknownOps) {
  Subscription sub;
  ClientReply r;
  auto j = reply_of("{nope", nullptr, sub, &r);
  EXPECT_TRUE(r.malformed);
  // Names where and what: a client can fix its message from the reply alone.
  EXPECT_EQ(j["message"].get<std::string>().rfind("malformed JSON: parse error at line 1, column 3: ", 0), 0u)
      << j["message"];
  j = reply_of("{\"op\":\"subscribe\",\n\"rate_hz\":1e400}", nullptr, sub, &r);
  EXPECT_TRUE(r.malformed);
  EXPECT_EQ(j["message"], "malformed JSON: number overflow parsing '1e400'");
  j = reply_of(R"({"no_op":1})", nullptr, sub, &r);
  EXPECT_FALSE(r.malformed);
  EXPECT_EQ(j["message"], "a message must be a JSON object with a string \"op\"");
  j = reply_of(R"({"op":"dance"})", nullptr, sub);
  EXPECT_EQ(j["message"], "unknown op 'dance' (expected subscribe)");
  FakeControl control;
  j = reply_of(R"({"op":"dance"})", &control, sub);
  EXPECT_EQ(j["message"], "unknown op 'dance' (expected subscribe, pause, resume, seek, speed, loop, replay)");
}

TEST(ClientMessages, ControlOpsGoToTheSource) {
  Subscription sub;
  FakeControl control;
  EXPECT_EQ(reply_of(R"({"op":"pause"})", &control, sub)["state"], "paused");
  const auto j = reply_of(R"({"op":"speed"})", &control, sub);
  EXPECT_EQ(j["op"], "error");
  EXPECT_EQ(j["message"], "'speed' must be a number");
}

// A client flooding control messages gets rate_limited errors past its budget; the ops are not
// carried out, and subscribe and the queries are never limited.
TEST(ClientMessages, ControlMessagesPastTheClientsBudgetAreRateLimited) {
  const StreamInfo info = test::two_chain_stream();
  Subscription sub;
  FakeControl control;
  FakeAlgorithms algorithms;
  ControlRateLimit limit(/*rate=*/1.0, /*burst=*/3.0);
  int limited = 0;
  for (int i = 0; i < 10; ++i) {
    const ClientReply r = handle_client_message(R"({"op":"set_algorithm","algorithm":"ccd"})", info, &control, sub,
                                                &algorithms, &limit);
    if (r.rate_limited) {
      ++limited;
      EXPECT_EQ(nlohmann::json::parse(r.text)["code"], "rate_limited");
    }
  }
  EXPECT_EQ(algorithms.switches, 3) << "the burst is carried out, the rest is not";
  EXPECT_EQ(limited, 7);
  EXPECT_TRUE(handle_client_message(R"({"op":"pause"})", info, &control, sub, &algorithms, &limit).rate_limited);
  for (int i = 0; i < 5; ++i) {
    EXPECT_FALSE(handle_client_message(R"({"op":"subscribe","rate_hz":30})", info, &control, sub, &algorithms, &limit)
                     .rate_limited);
    EXPECT_FALSE(handle_client_message(R"({"op":"algorithms"})", info, &control, sub, &algorithms, &limit).rate_limited);
  }
}

TEST(ClientMessages, ControlRateLimitRefillsAtItsRate) {
  using namespace std::chrono_literals;
  ControlRateLimit limit(/*rate=*/10.0, /*burst=*/2.0);
  const auto t0 = ControlRateLimit::Clock::now();
  EXPECT_TRUE(limit.allow(t0));
  EXPECT_TRUE(limit.allow(t0));
  EXPECT_FALSE(limit.allow(t0));
  EXPECT_FALSE(limit.allow(t0 + 50ms));   // half a token
  EXPECT_TRUE(limit.allow(t0 + 110ms));   // one token after 100 ms at 10/s
  EXPECT_FALSE(limit.allow(t0 + 111ms));
  EXPECT_TRUE(limit.allow(t0 + 10s));     // refills to the burst, no more
  EXPECT_TRUE(limit.allow(t0 + 10s));
  EXPECT_FALSE(limit.allow(t0 + 10s));
}

TEST(ClientMessages, AlgorithmOpsGoToTheSolver) {
  Subscription sub;
  FakeAlgorithms algorithms;
  EXPECT_EQ(reply_of(R"({"op":"algorithms"})", nullptr, sub, nullptr, &algorithms)["op"], "algorithms");
  EXPECT_EQ(reply_of(R"({"op":"set_algorithm","algorithm":"ccd"})", nullptr, sub, nullptr, &algorithms)["switched"], true);
  EXPECT_EQ(algorithms.switches, 1);
  auto j = reply_of(R"({"op":"set_algorithm","algorithm":"x"})", nullptr, sub, nullptr, &algorithms);
  EXPECT_EQ(j["code"], "bad_request");
  EXPECT_EQ(j["message"], "unknown algorithm");
  j = reply_of(R"({"op":"dance"})", nullptr, sub, nullptr, &algorithms);
  EXPECT_EQ(j["message"], "unknown op 'dance' (expected subscribe, algorithms, set_algorithm)");
}

TEST(ClientMessages, AlgorithmOpsWithoutSwitchingAreUnknown) {
  Subscription sub;
  const auto j = reply_of(R"({"op":"set_algorithm","algorithm":"ccd"})", nullptr, sub);
  EXPECT_EQ(j["message"], "unknown op 'set_algorithm' (expected subscribe)");
}

}  // namespace
}  // namespace legik::server
