#include "server/ws_publisher.hpp"

#include <future>
#include <mutex>
#include <set>
#include <thread>

#include <boost/asio/post.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/server/stream_fixture.hpp"
#include "server/ws_senders.hpp"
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

TEST_F(PublisherTest, TimesEachFramesFirstWriteFromItsReceipt) {
  add();
  add();
  FrameRecord f = test::sample_frame(0);
  f.t.rx_ns = realtime_ns() - 2'000'000;  // received 2 ms ago
  publisher.publish(f);
  ASSERT_EQ(metrics.first_send_us.count(), 1u);  // once per frame, not per client
  EXPECT_GE(metrics.first_send_us.max(), 2000.0);
  EXPECT_LT(metrics.first_send_us.max(), 2000.0 + 1e6);
  publisher.set_writes_inline(false);  // sender threads write: not timed here
  f.seq = 1;
  publisher.publish(f);
  EXPECT_EQ(metrics.first_send_us.count(), 1u);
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

namespace legik::server {
namespace {

//! Records the thread each message arrives on and the frames in arrival order.
class ThreadRecordingClient final : public WsClient {
 public:
  void send(SharedText text, bool is_frame) override {
    const std::lock_guard lock(mutex);
    threads.insert(std::this_thread::get_id());
    if (is_frame) frames.push_back(text);
  }
  void close_going_away() override {}
  const Subscription& subscription() const noexcept override { return sub_; }
  ClientStats stats() const noexcept override { return {}; }

  std::mutex mutex;
  std::set<std::thread::id> threads;
  std::vector<SharedText> frames;

 private:
  Subscription sub_;
};

// Waits (bounded) until `thread` has run every handler posted to it before this call.
void flush(SenderThread& thread) {
  std::promise<void> done;
  asio::post(thread.io(), [&done] { done.set_value(); });
  ASSERT_EQ(done.get_future().wait_for(std::chrono::seconds(10)), std::future_status::ready);
}

TEST(SenderThreads, DeliveriesRunOnTheSenderThreadInOrderSharingTheText) {
  SenderThreads senders(2);
  ASSERT_EQ(senders.size(), 2u);
  SenderThread& first = senders.assign();
  SenderThread& second = senders.assign();
  EXPECT_NE(&first, &second);  // least loaded: one session each
  EXPECT_EQ(senders.sessions(), (std::vector<std::size_t>{1, 1}));
  auto a = std::make_shared<ThreadRecordingClient>();
  auto b = std::make_shared<ThreadRecordingClient>();
  std::vector<SharedText> texts;
  for (int i = 0; i < 1000; ++i) {
    texts.push_back(std::make_shared<const std::string>(std::to_string(i)));
    first.deliver(a, texts.back(), SenderThread::Kind::Frame);
    second.deliver(b, texts.back(), SenderThread::Kind::Frame);
  }
  // A drain gives each client one message per pass and posts the next pass behind other work,
  // so one flush is not enough: flush until both have everything (bounded).
  const auto delivered = [](ThreadRecordingClient& c) {
    const std::lock_guard lock(c.mutex);
    return c.frames.size();
  };
  for (int pass = 0; pass < 100000 && (delivered(*a) < texts.size() || delivered(*b) < texts.size()); ++pass) {
    flush(first);
    flush(second);
  }
  for (auto* c : {a.get(), b.get()}) {
    const std::lock_guard lock(c->mutex);
    EXPECT_EQ(c->threads.size(), 1u);
    EXPECT_EQ(c->threads.count(std::this_thread::get_id()), 0u);
    ASSERT_EQ(c->frames.size(), texts.size());
    for (std::size_t i = 0; i < texts.size(); ++i) EXPECT_EQ(c->frames[i].get(), texts[i].get()) << i;  // no copy
  }
  EXPECT_NE(*a->threads.begin(), *b->threads.begin());
  --first.sessions;
  EXPECT_EQ(&senders.assign(), &first);  // the one with fewer sessions now
  senders.stop();
  senders.stop();  // idempotent
}

// A burst for one client is given one message per pass, other work of the thread (here a
// marker posted after the burst was handed over) runs between passes.
TEST(SenderThreads, ABurstForOneClientIsDeliveredOneMessagePerPass) {
  SenderThreads senders(1);
  SenderThread& thread = senders.assign();
  auto a = std::make_shared<ThreadRecordingClient>();
  std::promise<void> hold;
  std::shared_future<void> held = hold.get_future().share();
  asio::post(thread.io(), [held] { held.wait(); });  // the thread is busy while the burst arrives
  std::vector<SharedText> texts;
  for (int i = 0; i < 5; ++i) {
    texts.push_back(std::make_shared<const std::string>(std::to_string(i)));
    thread.deliver(a, texts.back(), SenderThread::Kind::Frame);
  }
  std::size_t seen_by_marker = 99;
  asio::post(thread.io(), [&] {
    const std::lock_guard lock(a->mutex);
    seen_by_marker = a->frames.size();
  });
  hold.set_value();
  for (int pass = 0; pass < 100; ++pass) {  // each flush lets at least one more pass run
    flush(thread);
    const std::lock_guard lock(a->mutex);
    if (a->frames.size() == texts.size()) break;
  }
  const std::lock_guard lock(a->mutex);
  ASSERT_EQ(a->frames.size(), texts.size());
  for (std::size_t i = 0; i < texts.size(); ++i) EXPECT_EQ(a->frames[i].get(), texts[i].get()) << i;
  EXPECT_EQ(seen_by_marker, 1u);  // the first pass gave it one frame, then the marker ran
}

TEST(SenderThreads, CountZeroIsOnePerCore) {
  EXPECT_EQ(ws_thread_count(3), 3u);
  const unsigned cores = std::thread::hardware_concurrency();
  EXPECT_EQ(ws_thread_count(0), cores > 2 ? cores - 1 : 1u);  // a core stays with the server thread
}

}  // namespace
}  // namespace legik::server
