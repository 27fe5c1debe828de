#include "server/ws_publisher.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/server/stream_fixture.hpp"
#include "tests/support/alloc_guard.hpp"

namespace legik::server {
namespace {

//! Keeps only the latest frame text (as a client whose write completed would).
class FakeClient final : public WsClient {
 public:
  explicit FakeClient(Subscription sub) : sub_(sub) {}
  void send(SharedText text, bool is_frame) override {
    if (is_frame) {
      last_frame = std::move(text);
      ++frames;
    } else {
      last_other = std::move(text);
    }
  }
  void close_going_away() override { closed = true; }
  const Subscription& subscription() const noexcept override { return sub_; }
  ClientStats stats() const noexcept override { return {7, frames, 0}; }

  SharedText last_frame, last_other;
  std::uint64_t frames = 0;
  bool closed = false;

 private:
  Subscription sub_;
};

struct PublisherTest : ::testing::Test {
  StreamInfo info = test::two_chain_stream(120.0);
  Metrics metrics;
  WsPublisher publisher{info, metrics};

  std::shared_ptr<FakeClient> add(std::string_view subscribe = "{}") {
    std::string error;
    const auto sub = parse_subscribe(subscribe, info, error);
    EXPECT_TRUE(sub) << error;
    auto c = std::make_shared<FakeClient>(*sub);
    publisher.add(c);
    return c;
  }
};

TEST_F(PublisherTest, ClientsWithTheSameContentShareOneText) {
  auto a = add();
  auto b = add(R"({"rate_hz":60})");  // same content, other rate
  auto c = add(R"({"chains":["left"]})");
  publisher.publish(test::sample_frame(0));
  ASSERT_TRUE(a->last_frame && b->last_frame && c->last_frame);
  EXPECT_EQ(a->last_frame.get(), b->last_frame.get());  // serialized once
  EXPECT_NE(a->last_frame.get(), c->last_frame.get());
  EXPECT_EQ(nlohmann::json::parse(*c->last_frame)["chains"].size(), 1u);
  publisher.publish(test::sample_frame(1));  // odd seq: the 60 Hz client skips it
  EXPECT_EQ(a->frames, 2u);
  EXPECT_EQ(b->frames, 1u);
}

TEST_F(PublisherTest, PublishingAllocatesNothingAfterWarmUp) {
  auto a = add();
  auto b = add(R"({"fields":["pos"]})");
  FrameRecord f = test::sample_frame(0);
  for (std::uint64_t s = 0; s < 16; ++s) {  // warm-up: the pool grows to its working size
    f.seq = s;
    publisher.publish(f);
  }
  test::AllocGuard guard;
  for (std::uint64_t s = 16; s < 200; ++s) {
    f.seq = s;
    publisher.publish(f);
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(a->frames, 200u);
  EXPECT_EQ(b->frames, 200u);
}

TEST_F(PublisherTest, StatsGoOnlyToClientsThatAskedAndCloseAllClosesEveryone) {
  auto a = add();
  auto b = add(R"({"stats":true})");
  publisher.send_stats();
  EXPECT_FALSE(a->last_other);
  ASSERT_TRUE(b->last_other);
  EXPECT_EQ(nlohmann::json::parse(*b->last_other)["op"], "stats");
  EXPECT_EQ(publisher.client_stats().size(), 2u);
  publisher.remove(a.get());
  EXPECT_EQ(publisher.client_count(), 1u);
  publisher.close_all();
  EXPECT_TRUE(b->closed);
  EXPECT_FALSE(a->closed);
  EXPECT_EQ(publisher.client_count(), 0u);
}

}  // namespace
}  // namespace legik::server
