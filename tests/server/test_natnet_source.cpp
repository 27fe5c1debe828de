// NatNetSource on 127.0.0.1 against the Motive emulator: stream labels "Set:Marker" per marker
// set (Motive's "all" excluded), sets added by later model definitions appended, the frame path
// without allocation. Bounded in time; every port is chosen by the kernel.
#include "server/natnet_source.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>
#include <thread>

#include "protocol/c3d_file.hpp"
#include "protocol/subjects.hpp"
#include "server/natnet_capture.hpp"
#include "server/natnet_sim.hpp"
#include "tests/server/natnet_loopback.hpp"
#include "tests/support/alloc_guard.hpp"
#include "tests/support/test_data.hpp"

namespace legik::server {
namespace {

namespace asio = boost::asio;

using test::run_until;

Trial one_subject() { return test::moving_trial(/*gaps=*/false); }

//! Subjects A and B (B 1 m along x), as `legik combine` makes them.
Trial two_subjects() {
  static const Trial one = one_subject();
  const std::vector<SubjectPart> parts{{&one, "A"}, {&one, "B", Marker{1, 0, 0}}};
  return combine_subjects(parts);
}

NatNetClientOptions client_options(std::uint16_t port) {
  return test::loopback_client_options(port, std::chrono::milliseconds(500));
}

NatNetSimOptions sim_options() {
  NatNetSimOptions o;
  o.command_port = 0;
  o.data_port = 0;
  o.loop = true;
  return o;
}

//! The emulator serving a recording (a Trial or a capture) and a source connected to it, on one
//! io_context; both stopped on destruction.
struct Loopback {
  template <class Recording>
  Loopback(Recording recording, const NatNetSimOptions& o)
      : sim(io, std::move(recording), o), source(io, client_options(sim.command_port()), metrics) {
    sim.start();
  }
  ~Loopback() {
    source.stop();
    sim.stop();
  }
  asio::io_context io;
  Metrics metrics;
  NatNetSim sim;
  NatNetSource source;
};

bool ready(NatNetSource& source) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  return source.wait_ready([&] { return std::chrono::steady_clock::now() > deadline; });
}

std::vector<std::string> prefixed(const std::string& set, const std::vector<std::string>& labels) {
  std::vector<std::string> out;
  for (const auto& l : labels) out.push_back(set + ":" + l);
  return out;
}

TEST(NatNetSource, StreamLabelsNameTheSetWithoutDoublingAPrefix) {
  EXPECT_EQ(natnet_stream_label("Skeleton", "LKNE"), "Skeleton:LKNE");
  EXPECT_EQ(natnet_stream_label("Skeleton", "Skeleton:LKNE"), "Skeleton:LKNE");
  EXPECT_EQ(natnet_stream_label("Skeleton", "Skeleton_LKNE"), "Skeleton:LKNE");
  EXPECT_EQ(natnet_stream_label("Sk", "Skeleton_LKNE"), "Sk:Skeleton_LKNE");
  EXPECT_EQ(natnet_stream_label("A", "A"), "A:A");
}

TEST(NatNetSource, TwoMarkerSetsGiveSetPrefixedLabelsAndAllIsLeftOut) {
  const Trial trial = two_subjects();
  Loopback loop(trial, sim_options());
  auto& source = loop.source;
  ASSERT_TRUE(ready(source));
  const Trial one = one_subject();
  std::vector<std::string> want = prefixed("A", one.labels);
  for (const auto& l : prefixed("B", one.labels)) want.push_back(l);
  EXPECT_EQ(source.stream_trial().labels, want) << "sets in model-definition order, 'all' left out";
  EXPECT_EQ(trial.labels, want) << "the same labels as the combined file";

  int checked = 0;
  source.set_sink([&](const SourceFrame& f) {
    ASSERT_EQ(f.markers.size(), want.size());
    const auto k = static_cast<std::size_t>(f.source_frame - trial.first_frame) % trial.frame_count;
    const auto file = trial.frame(k);
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_NEAR(f.markers[i].x, file[i].x, 1e-6) << want[i];
      EXPECT_NEAR(f.markers[i].z, file[i].z, 1e-6) << want[i];
    }
    ++checked;
  });
  source.start();
  ASSERT_TRUE(run_until(loop.io, [&] { return checked >= 50; }, std::chrono::seconds(5)));
  EXPECT_EQ(source.unresolved_labels(), 0U);
}

// Motive 2.1's own model definitions (rigid body "RaceQuad", marker sets "RaceQuad" with
// Marker1..5 and "all" with RaceQuad_1..5), replayed verbatim.
TEST(NatNetSource, AMotiveAssetsMarkersArePrefixedWithItsName) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  Loopback loop(load_capture_tsv(data / "natnet/python_natnet/raw/traffic_udp_payloads.tsv"), sim_options());
  auto& source = loop.source;
  ASSERT_TRUE(ready(source));
  EXPECT_EQ(source.stream_trial().labels,
            (std::vector<std::string>{"RaceQuad:Marker1", "RaceQuad:Marker2", "RaceQuad:Marker3",
                                      "RaceQuad:Marker4", "RaceQuad:Marker5"}));
}

// B's asset is created 1 s into the stream: the new model definitions append B's labels after
// A's, the callback fires once with all of them, and only then do frames carry them.
TEST(NatNetSource, ASetAddedLaterAppendsItsLabelsAndSaysSoOnce) {
  const Trial trial = two_subjects();
  NatNetSimOptions o = sim_options();
  o.appears.push_back({"B", 1.0});
  Loopback loop(trial, o);
  auto& source = loop.source;
  ASSERT_TRUE(ready(source));
  const Trial one = one_subject();
  const std::vector<std::string> a_labels = prefixed("A", one.labels);
  ASSERT_EQ(source.stream_trial().labels, a_labels) << "B is not there yet";

  std::vector<std::vector<std::string>> changes;
  std::size_t frames_before = 0;
  std::size_t frames_after = 0;
  bool b_seen = false;
  source.set_on_labels_changed([&](const std::vector<std::string>& labels) {
    EXPECT_EQ(frames_after, 0U) << "called before the first frame with the new labels";
    changes.push_back(labels);
  });
  source.set_sink([&](const SourceFrame& f) {
    if (f.markers.size() == a_labels.size()) {
      EXPECT_TRUE(changes.empty());
      ++frames_before;
      return;
    }
    ASSERT_EQ(f.markers.size(), 2 * a_labels.size());
    ASSERT_EQ(changes.size(), 1U);
    ++frames_after;
    b_seen = b_seen || f.markers[a_labels.size()].valid();
    const auto k = static_cast<std::size_t>(f.source_frame - trial.first_frame) % trial.frame_count;
    EXPECT_NEAR(f.markers[0].x, trial.frame(k)[0].x, 1e-6) << "A keeps index 0";
  });
  source.start();
  ASSERT_TRUE(run_until(loop.io, [&] { return frames_after >= 100 && b_seen; }, std::chrono::seconds(5)));
  ASSERT_EQ(changes.size(), 1U);
  std::vector<std::string> want = a_labels;
  for (const auto& l : prefixed("B", one.labels)) want.push_back(l);
  EXPECT_EQ(changes[0], want) << "A's labels keep their indices, B's are appended";
  EXPECT_EQ(source.labels(), want);
  EXPECT_GT(frames_before, 0U);
  EXPECT_GE(source.client().stats().model_defs, 2U);
}

// Live frames: the dry run (set_prewarm) fires between frames, once per frame at most, from the
// frames' own spacing (100 Hz here: 10 ms, far above five leads of 1 ms).
TEST(NatNetSource, PrewarmRunsBetweenFramesAtTheirMeasuredSpacing) {
  NatNetSimOptions o = sim_options();
  o.rate = 100.0;
  Loopback loop(one_subject(), o);
  auto& source = loop.source;
  ASSERT_TRUE(ready(source));
  std::string events;
  int frames = 0;
  source.set_sink([&](const SourceFrame&) {
    events += 'f';
    ++frames;
  });
  source.set_prewarm({[&events](double period_us) {
                        EXPECT_GT(period_us, 5000.0);  // 100 Hz: about 10 ms
                        events += 'w';
                      },
                      1000.0});
  source.start();
  ASSERT_TRUE(run_until(loop.io, [&] { return frames >= 30; }, std::chrono::seconds(5)));
  EXPECT_EQ(events.find("ww"), std::string::npos) << events;
  EXPECT_GE(std::count(events.begin(), events.end(), 'w'), 15) << events;
  EXPECT_EQ(events.substr(0, 2), "ff") << "no spacing is known before the second frame";
}

// --subject-vanishes: B's markers are sent at the origin and unlabeled for 0.2 s; the source reads
// them as missing while A's stay seen, and B's come back.
TEST(NatNetSource, AVanishedSubjectReadsMissingWhileTheOtherStaysSeen) {
  const Trial trial = two_subjects();
  NatNetSimOptions o = sim_options();
  o.vanishes.push_back({"B", 1.0, 0.2});
  Loopback loop(trial, o);
  auto& source = loop.source;
  ASSERT_TRUE(ready(source));
  const std::size_t n = one_subject().labels.size();
  std::size_t b_missing = 0;
  std::size_t b_back = 0;
  std::size_t a_missing = 0;
  source.set_sink([&](const SourceFrame& f) {
    ASSERT_EQ(f.markers.size(), 2 * n);
    for (std::size_t i = 0; i < n; ++i) a_missing += f.markers[i].valid() ? 0 : 1;
    std::size_t b_valid = 0;
    for (std::size_t i = n; i < 2 * n; ++i) b_valid += f.markers[i].valid() ? 1 : 0;
    if (b_valid == 0) ++b_missing;
    if (b_valid == n && b_missing > 0) ++b_back;
  });
  source.start();
  ASSERT_TRUE(run_until(loop.io, [&] { return b_back >= 20; }, std::chrono::seconds(5)));
  EXPECT_GE(b_missing, 50U) << "0.2 s at 500 Hz is 100 frames (some may be sent before start)";
  EXPECT_LE(b_missing, 100U);
  EXPECT_EQ(a_missing, 0U);
}

// The frame path of a two-set stream (receive, parse, map to the labels, hand to the sink)
// allocates nothing once warm. The emulator runs as its own process so only the source is counted.
TEST(NatNetSource, TwoSetFramePathDoesNotAllocate) {
  const auto dir = test::scratch_dir("natnet_source_alloc");
  write_c3d(c3d_from_trial(two_subjects()), dir / "two.c3d");
  const auto ready_file = dir / "ready";
  const std::string command = "timeout 30 " + test::cli_path().string() + " natnet-sim " +
                              (dir / "two.c3d").string() +
                              " --loop --max-frames 5000 --command-port 0 --data-port 0 --ready-file " +
                              ready_file.string() + " 2>/dev/null &";
  ASSERT_EQ(std::system(command.c_str()), 0);
  int port = 0;
  for (int i = 0; i < 100 && port == 0; ++i) {
    std::ifstream in(ready_file);
    if (!(in >> port)) port = 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GT(port, 0) << "natnet-sim did not start";
  asio::io_context io;
  Metrics metrics;
  NatNetSource source(io, client_options(static_cast<std::uint16_t>(port)), metrics);
  ASSERT_TRUE(ready(source));
  ASSERT_EQ(source.labels().size(), 8U);
  std::size_t frames = 0;
  std::optional<test::AllocGuard> guard;
  std::size_t counted = 0;
  std::size_t measured = 0;
  source.set_sink([&](const SourceFrame& f) {
    EXPECT_EQ(f.markers.size(), 8U);
    if (++frames == 200) guard.emplace();  // warm: the Frame and buffers have their capacity
    if (frames == 700) {
      counted = guard->count();
      measured = frames - 200;
      guard.reset();
    }
  });
  source.start();
  ASSERT_TRUE(run_until(io, [&] { return frames >= 700; }, std::chrono::seconds(10)));
  EXPECT_EQ(measured, 500U);
  EXPECT_EQ(counted, 0U) << "allocations over " << measured << " frames";
  source.stop();
}

}  // namespace
}  // namespace legik::server
