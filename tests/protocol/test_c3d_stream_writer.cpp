// The incremental C3D writer: round trips through our reader, reads of a copy taken between
// flushes (what a SIGKILL leaves), frame counts past the 16-bit header words, header vs parameter
// consistency checked on the raw bytes, and write errors that keep the file valid.
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include <sys/resource.h>

#include <gtest/gtest.h>

#include "protocol/c3d_file.hpp"
#include "protocol/c3d_stream_writer.hpp"
#include "protocol/file_error.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

namespace fs = std::filesystem;

C3dStreamLayout layout(std::size_t points) {
  C3dStreamLayout l;
  for (std::size_t i = 0; i < points; ++i) l.labels.push_back("P" + std::to_string(i));
  l.rate = 120.0;
  return l;
}

//! A deterministic frame; point 1 is missing in every third frame.
std::vector<Marker> frame(std::size_t k, std::size_t points) {
  std::vector<Marker> m(points);
  for (std::size_t i = 0; i < points; ++i) {
    const double t = static_cast<double>(k) * 0.01 + static_cast<double>(i);
    m[i] = Marker{std::sin(t), std::cos(t) * 0.5, 0.001 * static_cast<double>(k % 1000)};
  }
  if (points > 1 && k % 3 == 0) m[1] = Marker::missing();
  return m;
}

std::vector<std::byte> bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::vector<char> c{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::vector<std::byte> out(c.size());
  std::memcpy(out.data(), c.data(), c.size());
  return out;
}

std::uint16_t u16(const std::vector<std::byte>& b, std::size_t off) {
  return static_cast<std::uint16_t>(std::to_integer<unsigned>(b[off]) | (std::to_integer<unsigned>(b[off + 1]) << 8));
}

//! Header words against the parameters, read from the raw bytes and through our reader.
void expect_consistent(const fs::path& path, std::size_t frames, std::size_t points) {
  SCOPED_TRACE(path.string());
  const auto b = bytes_of(path);
  ASSERT_GE(b.size(), 1024U);
  const std::size_t param_block = std::to_integer<std::size_t>(b[0]);
  const std::size_t blocks = std::to_integer<std::size_t>(b[(param_block - 1) * 512 + 2]);
  const std::size_t data_block = u16(b, 16);
  EXPECT_EQ(param_block, 2U);
  EXPECT_EQ(data_block, param_block + blocks) << "DATA_START right after the parameter section";
  EXPECT_EQ(u16(b, 2), points);
  EXPECT_EQ(u16(b, 4), 0U) << "no analog";
  EXPECT_GE(b.size(), (data_block - 1) * 512 + frames * points * 16) << "every declared frame is on disk";
  const C3dFile f = read_c3d(path);
  EXPECT_TRUE(f.warnings.empty() || frames == 0) << f.warnings.front();
  EXPECT_EQ(f.frame_count, frames);
  EXPECT_EQ(*f.find("POINT", "USED")->number(), static_cast<double>(points));
  EXPECT_EQ(*f.find("POINT", "DATA_START")->number(), static_cast<double>(data_block));
  const C3dParameter* pf = f.find("POINT", "FRAMES");
  ASSERT_NE(pf, nullptr);
  double declared = *pf->number();
  if (pf->type == C3dType::Int16) declared = static_cast<std::uint16_t>(static_cast<std::int16_t>(declared));
  EXPECT_EQ(declared, static_cast<double>(frames));
  const std::size_t last = u16(b, 8);
  if (frames <= 65535) {
    EXPECT_EQ(last + 1 - u16(b, 6), frames) << "header first/last frame";
  } else {
    EXPECT_EQ(last, 65535U);
    const C3dParameter* end = f.find("TRIAL", "ACTUAL_END_FIELD");
    ASSERT_NE(end, nullptr);
    const auto lo = static_cast<std::uint16_t>(*end->number(0));
    const auto hi = static_cast<std::uint16_t>(*end->number(1));
    EXPECT_EQ(lo | (static_cast<std::size_t>(hi) << 16), frames);
  }
}

TEST(C3dStreamWriter, RoundTripThroughOurReader) {
  const fs::path path = test::scratch_dir("stream_writer") / "rec.c3d";
  constexpr std::size_t kPoints = 5;
  C3dStreamLayout l = layout(kPoints);
  l.descriptions = {"a", "b", "c", "d", "e"};
  {
    C3dStreamWriter w(path, l);
    expect_consistent(path, 0, kPoints);
    for (std::size_t k = 0; k < 250; ++k) {
      w.append(frame(k, kPoints));
      if (k % 100 == 99) w.flush();
    }
    EXPECT_EQ(w.frames_flushed(), 200U);
    EXPECT_EQ(w.frames_pending(), 50U);
    w.close();
    EXPECT_EQ(w.frames_flushed(), 250U);
  }
  expect_consistent(path, 250, kPoints);
  const C3dFile f = read_c3d(path);
  EXPECT_EQ(f.point_labels(), l.labels);
  EXPECT_EQ(f.point_descriptions(), l.descriptions);
  EXPECT_EQ(f.point_units(), "m");
  EXPECT_EQ(f.rate, 120.0);
  const Trial t = to_trial(f);
  for (std::size_t k = 0; k < 250; ++k) {
    const auto want = frame(k, kPoints);
    for (std::size_t i = 0; i < kPoints; ++i) {
      const Marker& got = t.frame(k)[i];
      ASSERT_EQ(got.valid(), want[i].valid()) << k << " " << i;
      if (!want[i].valid()) continue;
      EXPECT_EQ(got.x, static_cast<double>(static_cast<float>(want[i].x)));
      EXPECT_EQ(got.z, static_cast<double>(static_cast<float>(want[i].z)));
    }
  }
}

TEST(C3dStreamWriter, CopyBetweenFlushesReadsUpToTheLastFlush) {
  const fs::path dir = test::scratch_dir("stream_writer_copy");
  const fs::path path = dir / "rec.c3d";
  C3dStreamWriter w(path, layout(3));
  for (std::size_t k = 0; k < 120; ++k) w.append(frame(k, 3));
  w.flush();
  for (std::size_t k = 120; k < 200; ++k) w.append(frame(k, 3));  // buffered, not flushed
  fs::copy_file(path, dir / "copy.c3d");
  expect_consistent(dir / "copy.c3d", 120, 3);
  // A process killed between writing frames and rewriting the header leaves extra data after
  // the declared frames: readers still see the last flush.
  {
    std::ofstream extra(dir / "copy.c3d", std::ios::binary | std::ios::app);
    const std::vector<char> junk(16 * 3 * 7, '\x7f');
    extra.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  expect_consistent(dir / "copy.c3d", 120, 3);
  w.close();
  expect_consistent(path, 200, 3);
}

TEST(C3dStreamWriter, MoreThan65535FramesAcrossFlushes) {
  const fs::path path = test::scratch_dir("stream_writer_long") / "long.c3d";
  constexpr std::size_t kFrames = 70000;
  C3dStreamWriter w(path, layout(2));
  const std::size_t blocks_at_open = w.data_offset();
  std::vector<C3dSample> s(2);
  for (std::size_t k = 0; k < kFrames; ++k) {
    s[0] = {static_cast<float>(k), 0.0F, 1.0F, 0.0F};
    s[1] = {0.0F, static_cast<float>(k), 2.0F, 0.0F};
    w.append_samples(s);
    if (k + 1 == 65535 || k + 1 == 65000) {
      w.flush();
      expect_consistent(path, k + 1, 2);
    }
  }
  w.close();
  EXPECT_EQ(w.data_offset(), blocks_at_open) << "DATA_START never moves";
  expect_consistent(path, kFrames, 2);
  const C3dFile f = read_c3d(path);
  ASSERT_EQ(f.frame_count, kFrames);
  EXPECT_EQ(f.sample(kFrames - 1, 0).x, static_cast<float>(kFrames - 1));
  EXPECT_EQ(f.sample(65535, 1).y, 65535.0F);
}

TEST(C3dStreamWriter, BadArgumentsAndUnwritablePaths) {
  const fs::path dir = test::scratch_dir("stream_writer_bad");
  EXPECT_THROW(C3dStreamWriter(dir / "x.c3d", layout(0)), std::invalid_argument);
  C3dStreamLayout no_rate = layout(2);
  no_rate.rate = 0.0;
  EXPECT_THROW(C3dStreamWriter(dir / "x.c3d", no_rate), std::invalid_argument);
  try {
    C3dStreamWriter w(dir / "no_such_dir" / "x.c3d", layout(2));
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_dir/x.c3d"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot create"), std::string::npos) << e.what();
  }
  if (fs::exists("/dev/full")) {
    try {
      C3dStreamWriter w("/dev/full", layout(2));
      FAIL() << "expected FileError";
    } catch (const FileError& e) {
      EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
    }
  }
  C3dStreamWriter w(dir / "ok.c3d", layout(2));
  try {
    C3dStreamWriter again(dir / "ok.c3d", layout(2), false);
    FAIL() << "expected FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("already exists"), std::string::npos) << e.what();
  }
  EXPECT_THROW(w.append(frame(0, 3)), std::invalid_argument);
  EXPECT_THROW(w.append_samples(std::vector<C3dSample>(3)), std::invalid_argument);
  w.close();
  EXPECT_THROW(w.append(frame(0, 2)), std::logic_error);
}

//! A file size limit (RLIMIT_FSIZE) stands in for a full disk: the flush fails, the file keeps
//! describing the last good flush, and once space is back the next flush writes everything.
TEST(C3dStreamWriter, FailedFlushKeepsTheFileValidAndRetries) {
  const fs::path path = test::scratch_dir("stream_writer_full") / "rec.c3d";
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);
  C3dStreamWriter w(path, layout(4));
  for (std::size_t k = 0; k < 10; ++k) w.append(frame(k, 4));
  w.flush();
  rlimit small = old;
  small.rlim_cur = w.data_offset() + 20 * 64;  // room for 20 frames of 4 points
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  for (std::size_t k = 10; k < 60; ++k) w.append(frame(k, 4));
  EXPECT_THROW(w.flush(), FileError);
  EXPECT_EQ(w.frames_flushed(), 10U);
  EXPECT_EQ(w.frames_pending(), 50U);
  expect_consistent(path, 10, 4);
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &old), 0);
  std::signal(SIGXFSZ, previous);
  w.flush();
  EXPECT_EQ(w.frames_flushed(), 60U);
  w.close();
  expect_consistent(path, 60, 4);
  const Trial t = to_trial(read_c3d(path));
  EXPECT_EQ(t.frame(59)[0].x, static_cast<double>(static_cast<float>(frame(59, 4)[0].x)));
}

}  // namespace
}  // namespace legik
