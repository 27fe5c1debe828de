// The --record publisher: what it writes per frame (markers under the stream's labels, joints as
// "<label>_<algorithm>", invalid where not solved), its metrics, and that every frame handed to
// it is either in the file or counted as dropped.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "protocol/c3d_file.hpp"
#include "protocol/file_error.hpp"
#include "server/recorder.hpp"
#include "tests/support/test_data.hpp"

namespace legik::server {
namespace {

std::vector<ChainInfo> two_chains() {
  ChainInfo left{"left", "thesis", "fabrik", "constrained", {"LASI", "LKNE", "left.hip"}, {}, {}, "explicit", ""};
  ChainInfo right{"right", "thesis", "fabrik", "constrained", {"LASI", "RKNE"}, {}, {}, "explicit", ""};
  return {left, right};
}

//! A frame of 3 markers; the right chain is solved only in even frames.
FrameRecord frame(std::size_t k, std::vector<Marker>& markers) {
  FrameRecord r;
  r.seq = k;
  markers = {Marker{1.0, 2.0, static_cast<double>(k)}, Marker::missing(), Marker{0.5, 0.25, 0.125}};
  r.markers = markers;
  r.chains.resize(2);
  r.chains[0].joint_count = 3;
  r.chains[0].status = SolveStatus::Converged;
  for (std::size_t j = 0; j < 3; ++j) r.chains[0].pos[j] = Vec3(0.1 * static_cast<double>(j), 0.0, 1.0 / 3.0);
  r.chains[1].joint_count = 2;
  r.chains[1].status = k % 2 == 0 ? SolveStatus::Degraded : SolveStatus::InvalidInput;
  r.chains[1].pos[0] = Vec3(-1.0, static_cast<double>(k), 0.0);
  r.chains[1].pos[1] = Vec3(NAN, 0.0, 0.0);
  return r;
}

TEST(Recorder, JointLabelsFollowLegikSolve) {
  EXPECT_EQ(recorded_joint_labels(two_chains()),
            (std::vector<std::string>{"LASI_fabrik", "LKNE_fabrik", "L_hip_fabrik", "LASI2_fabrik", "RKNE_fabrik"}));
}

TEST(Recorder, WritesMarkersAndJointsAndCountsThem) {
  const auto path = test::scratch_dir("recorder") / "rec.c3d";
  const std::vector<std::string> labels = {"LASI", "LKNE", "RKNE"};
  Metrics metrics;
  std::vector<Marker> markers;
  {
    Recorder rec(path.string(), labels, two_chains(), 100.0);
    EXPECT_EQ(rec.point_count(), 8U);
    for (std::size_t k = 0; k < 50; ++k) rec.publish(frame(k, markers));
    rec.on_tick(metrics);
    FrameRecord short_frame = frame(50, markers);
    short_frame.markers = std::span<const Marker>(markers).first(1);  // fewer markers than labels
    rec.publish(short_frame);
    rec.finish();
    rec.on_tick(metrics);
    EXPECT_EQ(rec.stats().frames_written, 51U);
    EXPECT_EQ(rec.stats().write_errors, 0U);
  }
  EXPECT_EQ(metrics.counters.record_frames, 51U);
  EXPECT_EQ(metrics.counters.record_dropped, 0U);
  EXPECT_GE(metrics.record_flush_us.count(), 1U);
  const C3dFile f = read_c3d(path);
  EXPECT_TRUE(f.warnings.empty());
  ASSERT_EQ(f.frame_count, 51U);
  EXPECT_EQ(f.point_labels(), (std::vector<std::string>{"LASI", "LKNE", "RKNE", "LASI_fabrik", "LKNE_fabrik",
                                                        "L_hip_fabrik", "LASI2_fabrik", "RKNE_fabrik"}));
  EXPECT_EQ(f.rate, 100.0);
  const Trial t = to_trial(f);
  EXPECT_EQ(t.frame(7)[0].z, 7.0);
  EXPECT_FALSE(t.frame(7)[1].valid()) << "a missing marker stays missing";
  EXPECT_EQ(t.frame(7)[4].x, static_cast<double>(0.1F));
  EXPECT_EQ(t.frame(7)[5].z, static_cast<double>(static_cast<float>(1.0 / 3.0)));
  EXPECT_FALSE(t.frame(7)[6].valid()) << "a chain that was not solved is invalid";
  EXPECT_EQ(t.frame(8)[6].y, 8.0) << "a degraded chain is recorded";
  EXPECT_FALSE(t.frame(8)[7].valid()) << "a non-finite joint is invalid";
  EXPECT_TRUE(t.frame(50)[0].valid());
  EXPECT_FALSE(t.frame(50)[2].valid()) << "markers the frame did not carry are missing";
}

TEST(Recorder, EveryFrameIsWrittenOrCountedWhenTheBufferFills) {
  const auto path = test::scratch_dir("recorder_full") / "rec.c3d";
  const std::vector<std::string> labels = {"A", "B"};
  std::vector<Marker> markers;
  Recorder rec(path.string(), labels, two_chains(), 100.0, RecorderOptions{1.0, 1 << 20, 60.0});
  constexpr std::size_t kFrames = 3000;  // > 10 buffers of 256 frames, no tick
  for (std::size_t k = 0; k < kFrames; ++k) rec.publish(frame(k, markers));
  rec.finish();
  const RecorderStats s = rec.stats();
  EXPECT_EQ(s.frames_written + s.frames_dropped, kFrames);
  EXPECT_GE(s.frames_written, 256U) << "the first full buffer goes to the idle writer";
  EXPECT_EQ(read_c3d(path).frame_count, s.frames_written);
}

// What a replay at speed max relies on: a producer that publishes only when ready_for_next()
// says so loses no frame, however far ahead of the disk it is.
TEST(Recorder, AProducerThatWaitsForReadyLosesNoFrame) {
  const auto path = test::scratch_dir("recorder_ready") / "rec.c3d";
  const std::vector<std::string> labels = {"A", "B"};
  std::vector<Marker> markers;
  Recorder rec(path.string(), labels, two_chains(), 100.0, RecorderOptions{1.0, 1 << 20, 60.0});
  constexpr std::size_t kFrames = 3000;  // > 10 buffers of 256 frames, no tick
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::size_t waits = 0;
  for (std::size_t k = 0; k < kFrames && std::chrono::steady_clock::now() < end; ++k) {
    while (!rec.ready_for_next() && std::chrono::steady_clock::now() < end) {
      ++waits;
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    rec.publish(frame(k, markers));
  }
  rec.finish();
  const RecorderStats s = rec.stats();
  EXPECT_EQ(s.frames_dropped, 0u);
  EXPECT_EQ(s.frames_written, kFrames);
  EXPECT_EQ(read_c3d(path).frame_count, kFrames);
  std::printf("waited %zu times for the writer\n", waits);
}

TEST(Recorder, MarkersShareTheJointsOutputAxes) {
  const auto path = test::scratch_dir("recorder_axes") / "rec.c3d";
  const std::vector<std::string> labels = {"A", "B", "C"};
  RecorderOptions options;
  options.marker_rotation << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // +z up -> +y up
  std::vector<Marker> markers;
  {
    Recorder rec(path.string(), labels, two_chains(), 100.0, options);
    rec.publish(frame(4, markers));
  }
  const Trial t = to_trial(read_c3d(path));
  EXPECT_EQ(t.frame(0)[0].x, 1.0);
  EXPECT_EQ(t.frame(0)[0].y, 4.0) << "z became y";
  EXPECT_EQ(t.frame(0)[0].z, -2.0);
  EXPECT_FALSE(t.frame(0)[1].valid());
}

TEST(Recorder, RefusesAnExistingFileAndAnUnwritablePath) {
  const auto dir = test::scratch_dir("recorder_bad");
  const std::vector<std::string> labels = {"A"};
  { Recorder first((dir / "x.c3d").string(), labels, two_chains(), 100.0); }
  EXPECT_THROW(Recorder((dir / "x.c3d").string(), labels, two_chains(), 100.0), FileError);
  EXPECT_THROW(Recorder((dir / "missing" / "x.c3d").string(), labels, two_chains(), 100.0), FileError);
}

}  // namespace
}  // namespace legik::server
