// OSC 1.0 encoding: golden bytes of one message and one bundle (written out by hand from the
// spec's layout), padding of every string length, overflow.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "protocol/osc_writer.hpp"

namespace legik {
namespace {

std::string hex(std::span<const std::byte> bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (std::byte b : bytes) {
    const auto v = static_cast<unsigned>(b);
    out += digits[v >> 4];
    out += digits[v & 15];
  }
  return out;
}

TEST(OscWriter, MessageGoldenBytes) {
  std::array<std::byte, 64> buf{};
  OscWriter w(buf);
  w.begin_message("/VMC/Ext/OK", "i");
  w.add_int(1);
  w.end_message();
  ASSERT_FALSE(w.overflowed());
  // "/VMC/Ext/OK" + 1 NUL (12), ",i" + 2 NUL (4), int32 1 big-endian.
  EXPECT_EQ(hex(w.bytes()),
            "2f564d432f4578742f4f4b00"
            "2c690000"
            "00000001");
}

TEST(OscWriter, BundleGoldenBytes) {
  std::array<std::byte, 256> buf{};
  OscWriter w(buf);
  w.begin_bundle();
  w.begin_message("/VMC/Ext/Bone/Pos", "sfffffff");
  w.add_string("Hips");
  for (float f : {0.0f, 1.0f, -0.5f, 0.0f, 0.0f, 0.0f, 1.0f}) w.add_float(f);
  w.end_message();
  w.begin_message("/VMC/Ext/T", "f");
  w.add_float(1.5f);
  w.end_message();
  ASSERT_FALSE(w.overflowed());
  EXPECT_EQ(w.size(), 16u + 4u + 68u + 4u + 20u);
  EXPECT_EQ(hex(w.bytes()),
            "2362756e646c6500"          // "#bundle\0"
            "0000000000000001"          // time tag 1: immediately
            "00000044"                  // element size 68
            "2f564d432f4578742f426f6e652f506f73000000"  // "/VMC/Ext/Bone/Pos" + 3 NUL
            "2c73666666666666660000" "00"  // ",sfffffff" + 3 NUL
            "4869707300000000"          // "Hips" + 4 NUL
            "00000000" "3f800000" "bf000000"              // position 0, 1, -0.5
            "00000000" "00000000" "00000000" "3f800000"   // quaternion 0, 0, 0, 1
            "00000014"                  // element size 20
            "2f564d432f4578742f540000"  // "/VMC/Ext/T" + 2 NUL
            "2c660000"                  // ",f"
            "3fc00000");                // 1.5
}

TEST(OscWriter, StringsArePaddedToFourBytesWithAtLeastOneNul) {
  std::array<std::byte, 64> buf{};
  OscWriter w(buf);
  for (std::size_t n = 0; n < 9; ++n) {
    w.clear();
    w.add_string(std::string(n, 'a'));
    EXPECT_EQ(w.size(), (n / 4 + 1) * 4) << n;
    EXPECT_EQ(w.bytes()[n], std::byte{0});
  }
}

TEST(OscWriter, OverflowWritesNothing) {
  std::array<std::byte, 24> buf{};
  OscWriter w(buf);
  w.begin_bundle();
  w.begin_message("/VMC/Ext/T", "f");
  w.add_float(1.0f);
  w.end_message();
  EXPECT_TRUE(w.overflowed());
  EXPECT_TRUE(w.bytes().empty());
  w.clear();
  EXPECT_FALSE(w.overflowed());
  w.begin_message("/a", "i");
  w.add_int(-2);
  EXPECT_EQ(hex(w.bytes()), "2f6100002c690000fffffffe");
}

}  // namespace
}  // namespace legik
