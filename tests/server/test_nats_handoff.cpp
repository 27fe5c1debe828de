#include "server/nats_handoff.hpp"

#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "tests/support/alloc_guard.hpp"

namespace legik::server {
namespace {

TEST(NatsHandoff, KeepsOrderAndDropsWhenFull) {
  NatsHandoff h(3, 16);
  EXPECT_TRUE(h.front().empty());
  EXPECT_TRUE(h.push("a"));
  EXPECT_TRUE(h.push("bb"));
  EXPECT_TRUE(h.push("ccc"));
  EXPECT_FALSE(h.push("d"));  // full: dropped, counted
  EXPECT_EQ(h.dropped(), 1U);
  EXPECT_EQ(h.queued(), 3U);
  EXPECT_EQ(h.front(), "a");
  h.pop();
  EXPECT_TRUE(h.push("e"));  // a freed slot is reused
  for (const char* want : {"bb", "ccc", "e"}) {
    EXPECT_EQ(h.front(), want);
    h.pop();
  }
  EXPECT_TRUE(h.front().empty());
  EXPECT_EQ(h.dropped(), 1U);
}

TEST(NatsHandoff, MessageLongerThanASlotIsDropped) {
  NatsHandoff h(2, 4);
  EXPECT_TRUE(h.push("four"));
  EXPECT_FALSE(h.push("fives"));
  EXPECT_EQ(h.dropped(), 1U);
  EXPECT_EQ(h.queued(), 1U);
}

TEST(NatsHandoff, PushNeverAllocates) {
  NatsHandoff h(4, 1024);
  const std::string frame(900, 'x');
  test::AllocGuard guard;
  for (int i = 0; i < 100; ++i) {
    (void)h.push(frame);  // full after 4: the rest are drops
    if (i % 3 == 0 && !h.front().empty()) h.pop();
  }
  EXPECT_EQ(guard.count(), 0U);
  EXPECT_GT(h.dropped(), 0U);
}

TEST(NatsHandoff, ConsumerThreadSeesEveryMessageInOrder) {
  NatsHandoff h(8, 32);
  constexpr int kCount = 20000;
  int received = 0;
  bool ordered = true;
  std::thread consumer([&] {
    while (received < kCount) {
      const std::uint32_t seen = h.wakes();
      for (std::string_view m = h.front(); !m.empty(); m = h.front()) {
        ordered = ordered && m == std::to_string(received);
        ++received;
        h.pop();
      }
      if (received < kCount && h.front().empty()) h.wait(seen);
    }
  });
  for (int i = 0; i < kCount; ++i) {
    const std::string m = std::to_string(i);
    while (!h.push(m)) std::this_thread::yield();  // a producer that retries loses nothing
  }
  consumer.join();
  EXPECT_EQ(received, kCount);
  EXPECT_TRUE(ordered);
}

}  // namespace
}  // namespace legik::server
