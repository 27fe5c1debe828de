// Bad input: every fault is a FileError naming the file (and the byte offset where known);
// truncation and corruption never crash or hang.
#include <cstring>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "protocol/c3d_bytes.hpp"
#include "protocol/c3d_file.hpp"
#include "protocol/c3d_format.hpp"
#include "protocol/file_error.hpp"
#include "tests/protocol/c3d_test_util.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

std::vector<std::byte> valid_file() {
  return encode_c3d(c3d_from_trial(test::synthetic_trial(5, 40)));
}

std::vector<std::byte> file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> out(chars.size());
  std::memcpy(out.data(), chars.data(), chars.size());
  return out;
}

//! Parses and expects a FileError naming "bad.c3d" at `offset`; returns its message.
std::string expect_error_at(std::span<const std::byte> bytes, std::uint64_t offset) {
  try {
    (void)parse_c3d(bytes, "bad.c3d");
  } catch (const FileError& e) {
    EXPECT_EQ(e.file(), "bad.c3d");
    EXPECT_EQ(e.offset(), offset) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.c3d: at byte " + std::to_string(offset), 0), 0U)
        << e.what();
    return e.what();
  }
  ADD_FAILURE() << "expected a FileError at byte " << offset;
  return {};
}

//! Either a result or a FileError naming the file: nothing else may escape.
void parse_or_file_error(std::span<const std::byte> bytes) {
  try {
    const C3dFile f = parse_c3d(bytes, "bad.c3d");
    EXPECT_EQ(f.points.size(), f.frame_count * f.point_count);
  } catch (const FileError& e) {
    EXPECT_EQ(e.file(), "bad.c3d");
  }
}

TEST(C3dBadInput, EmptyFileIsAClearError) {
  const auto msg = expect_error_at({}, 0);
  EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
}

TEST(C3dBadInput, SharedEmptyFileNamesItsPath) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto path = data / "c3d" / "btk" / "others" / "Empty.c3d";
  try {
    (void)read_c3d(path);
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
}

TEST(C3dBadInput, MissingFileIsAFileError) {
  EXPECT_THROW((void)read_c3d("/nonexistent/dir/x.c3d"), FileError);
  EXPECT_THROW((void)read_c3d(std::filesystem::temp_directory_path()), FileError);
}

TEST(C3dBadInput, ShorterThanTheHeaderBlock) {
  auto bytes = valid_file();
  bytes.resize(300);
  const auto msg = expect_error_at(bytes, 300);
  EXPECT_NE(msg.find("shorter than the 512-byte"), std::string::npos) << msg;
}

TEST(C3dBadInput, WrongMagicByte) {
  auto bytes = valid_file();
  bytes[1] = std::byte{0x51};
  const auto msg = expect_error_at(bytes, 1);
  EXPECT_NE(msg.find("0x51"), std::string::npos) << msg;
}

TEST(C3dBadInput, ParameterSectionPastTheEnd) {
  auto bytes = valid_file();
  bytes[0] = std::byte{200};
  const auto msg = expect_error_at(bytes, 0);
  EXPECT_NE(msg.find("past the end"), std::string::npos) << msg;
  bytes[0] = std::byte{0};
  (void)expect_error_at(bytes, 0);
}

TEST(C3dBadInput, UnknownProcessorType) {
  auto bytes = valid_file();
  bytes[512 + 3] = std::byte{99};
  const auto msg = expect_error_at(bytes, 515);
  EXPECT_NE(msg.find("processor type 99"), std::string::npos) << msg;
}

TEST(C3dBadInput, DataStartPastTheEnd) {
  auto bytes = valid_file();
  c3d::store_u16(bytes.data() + c3d::kHeaderDataStart, 60000);
  const auto msg = expect_error_at(bytes, c3d::kHeaderDataStart);
  EXPECT_NE(msg.find("past the end"), std::string::npos) << msg;
}

TEST(C3dBadInput, NonFiniteScale) {
  auto bytes = valid_file();
  c3d::store_float(bytes.data() + c3d::kHeaderScale, std::numeric_limits<float>::infinity());
  (void)expect_error_at(bytes, c3d::kHeaderScale);
}

TEST(C3dBadInput, AbsurdCountsReadOnlyWhatIsThere) {
  auto bytes = valid_file();
  c3d::store_u16(bytes.data() + c3d::kHeaderPointCount, 65535);
  c3d::store_u16(bytes.data() + c3d::kHeaderAnalogWords, 65535);
  c3d::store_u16(bytes.data() + c3d::kHeaderLastFrame, 65534);
  const C3dFile f = parse_c3d(bytes, "bad.c3d");
  EXPECT_EQ(f.frame_count, 0U);
  EXPECT_TRUE(f.points.empty());
  ASSERT_FALSE(f.warnings.empty());
  bool short_warning = false;
  for (const auto& w : f.warnings) short_warning |= w.find("data section short") != std::string::npos;
  EXPECT_TRUE(short_warning);
}

TEST(C3dBadInput, ParameterBlockCountPastTheEndIsClamped) {
  auto bytes = valid_file();
  bytes[512 + 2] = std::byte{255};
  const C3dFile f = parse_c3d(bytes, "bad.c3d");
  EXPECT_EQ(f.point_count, 5U);
  EXPECT_FALSE(f.warnings.empty());
}

TEST(C3dBadInput, BackwardParameterOffsetStopsTheWalk) {
  auto bytes = valid_file();
  // First item: the POINT group record "POINT" → its next-offset word follows the name.
  const std::size_t next_at = 512 + 4 + 2 + 5;
  c3d::store_u16(bytes.data() + next_at, static_cast<std::uint16_t>(-3));
  const C3dFile f = parse_c3d(bytes, "bad.c3d");
  ASSERT_FALSE(f.warnings.empty());
  EXPECT_NE(f.warnings.front().find("at byte " + std::to_string(next_at)), std::string::npos)
      << f.warnings.front();
}

TEST(C3dBadInput, TruncationAtEveryCutPointIsSurvivedOrReported) {
  const auto whole = valid_file();
  const C3dFile full = parse_c3d(whole, "whole.c3d");
  const std::size_t frame_bytes = full.point_count * 16;
  const std::size_t data_at = whole.size() - full.frame_count * frame_bytes;
  for (std::size_t cut = 0; cut < whole.size(); cut += (cut < data_at + 64 ? 1 : 37)) {
    SCOPED_TRACE(cut);
    const std::span<const std::byte> part(whole.data(), cut);
    if (cut < 512 || cut < data_at) {
      try {
        const C3dFile f = parse_c3d(part, "bad.c3d");
        EXPECT_FALSE(f.warnings.empty());
      } catch (const FileError& e) {
        EXPECT_EQ(e.file(), "bad.c3d");
        EXPECT_TRUE(e.offset().has_value());
      }
      continue;
    }
    const C3dFile f = parse_c3d(part, "bad.c3d");
    EXPECT_EQ(f.frame_count, (cut - data_at) / frame_bytes);
    ASSERT_FALSE(f.warnings.empty());
    EXPECT_NE(f.warnings.back().find("read " + std::to_string(f.frame_count)), std::string::npos)
        << f.warnings.back();
  }
}

TEST(C3dBadInput, RandomGarbageNeverCrashes) {
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < 300; ++i) {
    std::vector<std::byte> bytes(512 + static_cast<std::size_t>(rng() % 4096));
    for (auto& b : bytes) b = static_cast<std::byte>(byte(rng));
    if (i % 2 == 0) {
      bytes[0] = std::byte{2};
      bytes[1] = std::byte{0x50};
      bytes[512 + 3] = static_cast<std::byte>(84 + i % 3);
    }
    parse_or_file_error(bytes);
  }
}

TEST(C3dBadInput, SeededCorruptionOfRealFilesNeverCrashes) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  std::mt19937 rng(2026);
  for (const char* name : {"c3dorg/sample01/Eb015vi.c3d", "c3dorg/sample01/Eb015sr.c3d",
                           "btk/PiG/PiG_Calibration3_FF.c3d", "c3dorg/sample13/Dance.c3d"}) {
    SCOPED_TRACE(name);
    const auto original = file_bytes(data / "c3d" / name);
    ASSERT_GT(original.size(), 4096U);
    for (int i = 0; i < 150; ++i) {
      auto bytes = original;
      const int flips = 1 + static_cast<int>(rng() % 16);
      for (int j = 0; j < flips; ++j) {
        // Mostly header and parameter section, where the structure lives.
        const std::size_t limit = j % 4 == 0 ? bytes.size() : 4096;
        bytes[rng() % limit] = static_cast<std::byte>(rng() & 0xFFU);
      }
      if (i % 10 == 0) bytes.resize(rng() % bytes.size());
      parse_or_file_error(bytes);
    }
  }
}

}  // namespace
}  // namespace legik
