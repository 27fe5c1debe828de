// The frame hot path allocates nothing once warm: parsing a steady stream into one reused Frame,
// and encoding into one reused buffer. A counting global operator new checks it.
#include "protocol/natnet_parser.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "protocol/natnet_encoder.hpp"
#include "tests/support/byte_files.hpp"
#include "tests/support/test_data.hpp"

namespace {
std::atomic<std::size_t> g_allocations{0};
}  // namespace

// g++ 12 flags free() inside a replaced operator delete as mismatched; here it is the pair.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace legik::natnet {
namespace {

TEST(NatNetNoAlloc, ParsingTheCapturedStreamIntoOneFrameAllocatesNothingAfterWarmUp) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto packets =
      test::read_payload_tsv(data / "natnet/python_natnet/raw/traffic_udp_payloads.tsv");
  std::vector<std::span<const std::byte>> frames;
  for (const auto& p : packets) {
    if (p.payload.size() > 1 && p.payload[0] == std::byte{7}) frames.emplace_back(p.payload);
  }
  ASSERT_EQ(frames.size(), 518U);
  Frame frame;
  const std::size_t cold = g_allocations.load();
  ASSERT_TRUE(parse_frame(frames[0], {3, 0}, frame).ok());  // warm-up sizes the vectors
  const std::size_t before = g_allocations.load();
  EXPECT_GT(before - cold, 0U);  // the guard does count (the cold parse has to allocate)
  for (const auto& f : frames) {
    const ParseResult r = parse_frame(f, {3, 0}, frame);
    ASSERT_TRUE(r.ok());
  }
  EXPECT_EQ(g_allocations.load() - before, 0U);
}

TEST(NatNetNoAlloc, SteadyFramesWithMarkerSetsReuseCapacity) {
  Frame source;
  source.marker_sets = {{"LeftLeg", std::vector<Vec3f>(12)}, {"RightLeg", std::vector<Vec3f>(12)}};
  source.labeled_markers.resize(200);
  source.rigid_bodies.resize(3);
  std::vector<std::byte> bytes;
  ASSERT_FALSE(encode_frame(source, {4, 1}, bytes));
  Frame frame;
  ASSERT_TRUE(parse_frame(bytes, {4, 1}, frame).ok());
  const std::size_t before = g_allocations.load();
  for (int i = 0; i < 100; ++i) {
    source.frame_number = i;
    ASSERT_FALSE(encode_frame(source, {4, 1}, bytes));
    ASSERT_TRUE(parse_frame(bytes, {4, 1}, frame).ok());
  }
  EXPECT_EQ(g_allocations.load() - before, 0U);
  EXPECT_EQ(frame, source);
}

}  // namespace
}  // namespace legik::natnet
