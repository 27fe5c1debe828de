// Bad packets: truncated, oversized, garbage → exact error codes, never a crash.
#include "protocol/natnet_parser.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "protocol/byte_writer.hpp"
#include "protocol/natnet_encoder.hpp"
#include "tests/support/byte_files.hpp"
#include "tests/support/test_data.hpp"

namespace legik::natnet {
namespace {

constexpr NatNetVersion k30{3, 0};

std::vector<std::byte> frame_v3(const std::filesystem::path& data) {
  return test::read_bytes(data / "natnet/python_natnet/mocapframe_packet_v3.bin");
}

void set_payload_size(std::vector<std::byte>& packet) {
  ByteWriter(packet).patch(2, static_cast<std::uint16_t>(packet.size() - 4));
}

void put_i32(std::vector<std::byte>& packet, std::size_t offset, std::int32_t v) {
  ByteWriter(packet).patch(offset, v);
}

std::error_code strict(const std::vector<std::byte>& packet, NatNetVersion v = k30) {
  Frame f;
  return parse_frame(packet, v, f, ParseMode::Strict).error;
}

TEST(NatNetErrors, HeaderAndLength) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  auto packet = frame_v3(data);
  EXPECT_EQ(strict({packet.begin(), packet.begin() + 3}), NatNetError::HeaderTooShort);
  EXPECT_EQ(strict({}), NatNetError::HeaderTooShort);
  auto cut = packet;
  cut.pop_back();  // header still says 332
  EXPECT_EQ(strict(cut), NatNetError::LengthMismatch);
  auto longer = packet;
  longer.push_back(std::byte{0});  // datagram longer than its header
  EXPECT_EQ(strict(longer), NatNetError::LengthMismatch);
  Frame f;
  const ParseResult lenient = parse_frame(longer, k30, f, ParseMode::Lenient);
  EXPECT_TRUE(lenient.ok());
  EXPECT_EQ(lenient.warning, NatNetError::LengthMismatch);
  EXPECT_EQ(f.frame_number, 162734);
}

TEST(NatNetErrors, TruncatedAndTrailing) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  auto packet = frame_v3(data);
  auto cut = packet;
  cut.pop_back();
  set_payload_size(cut);  // consistent header, payload one byte short of the eod tag
  EXPECT_EQ(strict(cut), NatNetError::Truncated);
  auto extra = packet;
  extra.push_back(std::byte{0});
  set_payload_size(extra);
  EXPECT_EQ(strict(extra), NatNetError::TrailingBytes);
  Frame f;
  const ParseResult r = parse_frame(extra, k30, f, ParseMode::Lenient);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.warning, NatNetError::TrailingBytes);
  EXPECT_EQ(f.labeled_markers.size(), 6U);
}

TEST(NatNetErrors, LenientKeepsCompleteElementsOfATruncatedFrame) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  auto packet = frame_v3(data);
  // Labeled markers start at payload offset 122; each is 26 bytes. Cut inside the 6th (the
  // count still fits the bytes left at 20 bytes minimum per marker, so it is not a BadCount).
  const std::size_t first_marker = 4 + 122;
  packet.resize(first_marker + 5 * 26 + 10);
  set_payload_size(packet);
  Frame f;
  const ParseResult r = parse_frame(packet, k30, f, ParseMode::Lenient);
  EXPECT_EQ(r.error, NatNetError::Truncated);
  EXPECT_EQ(f.frame_number, 162734);
  EXPECT_EQ(f.other_markers.size(), 5U);
  EXPECT_EQ(f.rigid_bodies.size(), 1U);
  ASSERT_EQ(f.labeled_markers.size(), 5U);
  EXPECT_EQ(f.labeled_markers[4].marker_id(), 5U);
  EXPECT_EQ(f.transmit, 0U);  // not reached
}

TEST(NatNetErrors, BadCounts) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto packet = frame_v3(data);
  const std::size_t other_count = 4 + 8;  // frame number, marker-set count, then this
  for (std::int32_t bad : {-1, 6, 0x7FFFFFFF, static_cast<std::int32_t>(0x80000000)}) {
    auto p = packet;
    put_i32(p, other_count, bad);
    const auto ec = strict(p);
    if (bad == 6) {
      // 6 instead of 5 markers: the walk shifts by 12 bytes and fails later, never a crash.
      EXPECT_TRUE(ec) << bad;
    } else {
      EXPECT_EQ(ec, NatNetError::BadCount) << bad;
    }
  }
}

TEST(NatNetErrors, EndOfDataTag) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  auto p = frame_v3(data);
  put_i32(p, p.size() - 4, 1);
  EXPECT_EQ(strict(p), NatNetError::BadEndOfData);
  Frame f;
  const ParseResult r = parse_frame(p, k30, f, ParseMode::Lenient);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.warning, NatNetError::BadEndOfData);
}

TEST(NatNetErrors, Strings) {
  std::vector<std::byte> p;
  ByteWriter w(p);
  w.write(std::uint16_t{7});
  w.write(std::uint16_t{0});
  w.write(std::int32_t{1});  // frame number
  w.write(std::int32_t{1});  // one marker set
  auto name_only = p;
  const std::string long_name(300, 'A');
  const std::string short_name(10, 'A');
  w.write_bytes(std::as_bytes(std::span(long_name.data(), long_name.size())));
  set_payload_size(p);
  EXPECT_EQ(strict(p), NatNetError::BadString);  // no NUL within 256 bytes
  ByteWriter(name_only).write_bytes(std::as_bytes(std::span(short_name.data(), short_name.size())));
  set_payload_size(name_only);
  EXPECT_EQ(strict(name_only), NatNetError::Truncated);  // the packet ends inside the name
}

TEST(NatNetErrors, MessagesAndVersions) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = data / "natnet/python_natnet";
  const auto info = test::read_bytes(dir / "serverinfo_packet_v3.bin");
  EXPECT_EQ(strict(info), NatNetError::WrongMessage);
  EXPECT_EQ(strict(frame_v3(data), {1, 9}), NatNetError::UnsupportedVersion);
  EXPECT_EQ(strict(frame_v3(data), {5, 0}), NatNetError::UnsupportedVersion);
  Message m;
  std::vector<std::byte> unknown{std::byte{77}, std::byte{0}, std::byte{0}, std::byte{0}};
  EXPECT_EQ(parse_message(unknown, k30, m).error, NatNetError::UnknownMessage);
  auto echo = test::read_bytes(dir / "echorequest_packet_v3.bin");
  echo.pop_back();
  set_payload_size(echo);
  EXPECT_EQ(parse_message(echo, k30, m).error, NatNetError::Truncated);
  std::vector<std::byte> keepalive{std::byte{10}, std::byte{0}, std::byte{1}, std::byte{0},
                                   std::byte{0}};
  EXPECT_EQ(parse_message(keepalive, k30, m).error, NatNetError::TrailingBytes);
  std::vector<std::byte> request{std::byte{2}, std::byte{0}, std::byte{2}, std::byte{0},
                                 std::byte{'h'}, std::byte{'i'}};
  EXPECT_EQ(parse_message(request, k30, m).error, NatNetError::BadString);
  auto info_short = info;
  info_short.resize(4 + 200);
  set_payload_size(info_short);
  EXPECT_EQ(parse_message(info_short, k30, m).error, NatNetError::Truncated);
}

TEST(NatNetErrors, ModelDefUnknownTypeAndBlockCounts) {
  ModelDef model;
  model.descriptions.emplace_back(MarkerSetDesc{"set", {"a", "b"}});
  std::vector<std::byte> p;
  ASSERT_FALSE(encode_model_def(model, k30, p));
  put_i32(p, 8, 9);  // dataset type 9 in a 3.0 stream: no length, unrecoverable
  ModelDef parsed;
  EXPECT_EQ(parse_model_def(p, k30, parsed).error, NatNetError::UnknownDescription);

  model.descriptions.emplace_back(CameraDesc{"cam", {1, 2, 3}, {0, 0, 0, 1}});
  ASSERT_FALSE(encode_model_def(model, {4, 1}, p));
  put_i32(p, 8, 9);  // 4.1: the unknown dataset is skipped by its byte count
  ParseResult r = parse_model_def(p, {4, 1}, parsed);
  ASSERT_TRUE(r.ok()) << r.error.message();
  EXPECT_EQ(parsed.skipped_unknown, 1);
  ASSERT_EQ(parsed.descriptions.size(), 1U);
  EXPECT_EQ(std::get<CameraDesc>(parsed.descriptions[0]).name, "cam");

  ASSERT_FALSE(encode_model_def(model, {4, 1}, p));
  put_i32(p, 12, 20);  // wrong byte count for the marker set (really 14)
  EXPECT_EQ(parse_model_def(p, {4, 1}, parsed).error, NatNetError::BlockSizeMismatch);
  put_i32(p, 12, 100000);
  EXPECT_EQ(parse_model_def(p, {4, 1}, parsed).error, NatNetError::BadCount);
}

TEST(NatNetErrors, FrameBlockCountMismatch41) {
  Frame f;
  f.other_markers = {{1, 2, 3}, {4, 5, 6}};
  std::vector<std::byte> p;
  ASSERT_FALSE(encode_frame(f, {4, 1}, p));
  // frame number, marker-set count + bytes, other-marker count, then its byte count (24).
  put_i32(p, 4 + 4 + 8 + 4, 28);
  EXPECT_EQ(strict(p, {4, 1}), NatNetError::BlockSizeMismatch);
  Frame g;
  const ParseResult r = parse_frame(p, {4, 1}, g, ParseMode::Lenient);
  EXPECT_EQ(r.warning, NatNetError::BlockSizeMismatch);
  EXPECT_EQ(g.other_markers, f.other_markers);
}

//! Seeded random mutation of every real packet, parsed in every version and both modes:
//! the parser must return (ok or an error of its category) and never read past the payload.
TEST(NatNetErrors, RandomMutationsNeverCrash) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  std::vector<std::vector<std::byte>> seeds;
  for (const auto& e : std::filesystem::recursive_directory_iterator(data / "natnet")) {
    if (e.path().extension() == ".bin") seeds.push_back(test::read_bytes(e.path()));
  }
  ASSERT_FALSE(seeds.empty());
  const char* env = std::getenv("LEGIK_PROPERTY_COUNT");
  const int rounds = env != nullptr ? std::max(1, std::atoi(env)) * 20 : 2000;
  std::mt19937 rng(99U);
  const std::vector<NatNetVersion> versions{{2, 5}, {2, 7}, {2, 9}, {3, 0}, {4, 1}, {4, 2}};
  int errors = 0;
  for (int i = 0; i < rounds; ++i) {
    auto p = seeds[rng() % seeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < edits && !p.empty(); ++k) {
      const std::size_t at = rng() % p.size();
      switch (rng() % 4) {
        case 0: p[at] = static_cast<std::byte>(rng()); break;
        case 1: p.resize(at); break;
        case 2: p.insert(p.begin() + static_cast<std::ptrdiff_t>(at), static_cast<std::byte>(rng())); break;
        default:
          if (at + 4 <= p.size()) put_i32(p, at, static_cast<std::int32_t>(rng()));
      }
    }
    if (rng() % 2 == 0 && p.size() >= 4) set_payload_size(p);
    for (const auto v : versions) {
      for (const auto mode : {ParseMode::Strict, ParseMode::Lenient}) {
        Message m;
        const ParseResult r = parse_message(p, v, m, mode);
        if (r.error) {
          ++errors;
          EXPECT_EQ(&r.error.category(), &natnet_category());
        }
        EXPECT_LE(r.consumed + 4, std::max<std::size_t>(p.size(), 4));
      }
    }
  }
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace legik::natnet
