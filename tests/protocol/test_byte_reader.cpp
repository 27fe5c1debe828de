#include "protocol/byte_reader.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "protocol/byte_writer.hpp"

namespace legik {
namespace {

std::vector<std::byte> bytes(std::initializer_list<int> values) {
  std::vector<std::byte> out;
  for (int v : values) out.push_back(static_cast<std::byte>(v));
  return out;
}

TEST(ByteReader, ReadsLittleEndian) {
  const auto b = bytes({0x01, 0x02, 0x03, 0x04, 0x00, 0x00, 0xF0, 0x42});
  ByteReader r(b);
  std::uint16_t u16 = 0;
  ASSERT_TRUE(r.read(u16));
  EXPECT_EQ(u16, 0x0201);
  std::int16_t i16 = 0;
  ASSERT_TRUE(r.read(i16));
  EXPECT_EQ(i16, 0x0403);
  float f = 0;
  ASSERT_TRUE(r.read(f));
  EXPECT_EQ(f, 120.0F);
  EXPECT_EQ(r.remaining(), 0U);
}

TEST(ByteReader, FailedReadConsumesNothing) {
  const auto b = bytes({1, 2, 3});
  ByteReader r(b);
  std::uint32_t v = 7;
  EXPECT_FALSE(r.read(v));
  EXPECT_EQ(r.offset(), 0U);
  EXPECT_FALSE(r.skip(4));
  EXPECT_TRUE(r.skip(3));
  EXPECT_FALSE(r.seek(4));
}

TEST(ByteReader, Strings) {
  const auto b = bytes({'a', 'b', 0, 'c', 'd'});
  ByteReader r(b);
  std::string_view s;
  ASSERT_TRUE(r.read_cstr(s, 256));
  EXPECT_EQ(s, "ab");
  EXPECT_EQ(r.offset(), 3U);
  EXPECT_FALSE(r.read_cstr(s, 256));  // no NUL before the end
  EXPECT_EQ(r.offset(), 3U);
  ByteReader limited(b);
  EXPECT_FALSE(limited.read_cstr(s, 2));  // NUL is the 3rd byte: over a 2-byte limit
  ByteReader fixed(b);
  ASSERT_TRUE(fixed.read_fixed_cstr(s, 5));
  EXPECT_EQ(s, "ab");
  EXPECT_EQ(fixed.offset(), 5U);
  ByteReader too_short(b);
  EXPECT_FALSE(too_short.read_fixed_cstr(s, 6));
}

TEST(ByteWriter, WritesWhatTheReaderReads) {
  std::vector<std::byte> out;
  ByteWriter w(out);
  w.write(std::int32_t{-5});
  w.write(2.5);
  w.write_cstr("hi");
  w.write_fixed_cstr("x", 4);
  w.patch(0, std::int32_t{9});
  ASSERT_EQ(out.size(), 4U + 8U + 3U + 4U);
  ByteReader r(out);
  std::int32_t i = 0;
  double d = 0;
  std::string_view s;
  ASSERT_TRUE(r.read(i) && r.read(d) && r.read_cstr(s, 10));
  EXPECT_EQ(i, 9);
  EXPECT_EQ(d, 2.5);
  EXPECT_EQ(s, "hi");
  ASSERT_TRUE(r.read_fixed_cstr(s, 4));
  EXPECT_EQ(s, "x");
}

}  // namespace
}  // namespace legik
