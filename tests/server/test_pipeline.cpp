#include "server/pipeline.hpp"

#include <gtest/gtest.h>

#include "tests/support/recording_publisher.hpp"

namespace legik::server {
namespace {

std::vector<Marker> markers(std::size_t n, double v) {
  std::vector<Marker> m(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = {v, static_cast<double>(i), 0.0};
  return m;
}

SourceFrame frame_of(const std::vector<Marker>& m, std::int64_t number) {
  SourceFrame f;
  f.markers = m;
  f.source_frame = number;
  f.rx_ns = realtime_ns();
  f.capture_ns = f.rx_ns - 5;
  return f;
}

struct PipelineTest : ::testing::Test {
  Metrics metrics;
  test::CopyingSolver solver{2, 3};
  test::RecordingPublisher out;
  Pipeline pipeline{solver, metrics, PipelineOptions{1e6}};
  PipelineTest() { pipeline.add_publisher(out); }
};

TEST_F(PipelineTest, SolvesAndPublishesWithStageTimesAndSeq) {
  const auto m = markers(6, 1.0);
  for (int i = 0; i < 3; ++i) {
    pipeline.on_frame(frame_of(m, 10 + i));
  }
  ASSERT_EQ(out.frames.size(), 3u);
  for (std::uint64_t i = 0; i < 3; ++i) {
    const FrameRecord& r = out.frames[i];
    EXPECT_EQ(r.seq, i);
    EXPECT_EQ(r.source_frame, static_cast<std::int64_t>(10 + i));
    EXPECT_EQ(r.status, FrameStatus::Ok);
    EXPECT_EQ(r.t.capture_ns, r.t.rx_ns - 5);
    EXPECT_LE(r.t.rx_ns, r.t.solved_ns);
    EXPECT_LE(r.t.solved_ns, r.t.pub_ns);
    EXPECT_DOUBLE_EQ(r.total_us, static_cast<double>(r.t.pub_ns - r.t.rx_ns) / 1000.0);
    ASSERT_EQ(r.chains.size(), 2u);
    EXPECT_EQ(r.chains[1].pos[2], Vec3(1.0, 5.0, 0.0));
  }
  EXPECT_EQ(metrics.counters.frames_in, 3u);
  EXPECT_EQ(metrics.counters.frames_solved, 3u);
  EXPECT_EQ(metrics.counters.frames_published, 3u);
  EXPECT_EQ(metrics.counters.frames_dropped, 0u);
  EXPECT_EQ(metrics.solve_us.count(), 3u);
}

TEST_F(PipelineTest, EachSubjectsChainsAreCountedByStatus) {
  StreamInfo info;
  info.subjects = {{"A", {0}, SubjectState::Tracking, 0}, {"B", {1}, SubjectState::Calibrating, 0}};
  metrics.set_subjects(info);
  auto m = markers(6, 1.0);
  pipeline.on_frame(frame_of(m, 1));
  m[4] = Marker::missing();  // chain 1's input
  pipeline.on_frame(frame_of(m, 2));
  ASSERT_EQ(metrics.subjects.size(), 2u);
  EXPECT_EQ(metrics.subjects[0].converged, 2u);
  EXPECT_EQ(metrics.subjects[1].converged, 1u);
  EXPECT_EQ(metrics.subjects[1].missing_input, 1u);
}

TEST_F(PipelineTest, EveryFrameIsSolvedInTheSourcesHandlerInOrder) {
  const auto a = markers(6, 1.0);
  const auto b = markers(6, 2.0);
  pipeline.on_frame(frame_of(a, 1));
  // Published during the call: nothing is posted between a frame's receipt and its solve.
  ASSERT_EQ(out.frames.size(), 1u);
  EXPECT_EQ(out.frames[0].source_frame, 1);
  EXPECT_EQ(out.frames[0].chains[0].pos[0].x(), 1.0);
  pipeline.on_frame(frame_of(b, 2));
  ASSERT_EQ(out.frames.size(), 2u);
  EXPECT_EQ(out.frames[1].chains[0].pos[0].x(), 2.0);
  EXPECT_EQ(out.frames[1].seq, 1u);
  EXPECT_EQ(metrics.counters.frames_in, 2u);
  EXPECT_EQ(metrics.counters.frames_solved, 2u);
  EXPECT_EQ(metrics.counters.frames_dropped, 0u);
}

TEST_F(PipelineTest, DiscontinuityResetsTheSolverBeforeItsFrame) {
  const auto a = markers(6, 1.0);
  SourceFrame first = frame_of(a, 1);
  first.discontinuity = true;
  pipeline.on_frame(first);
  pipeline.on_frame(frame_of(a, 2));
  EXPECT_EQ(solver.resets, 1);
}

TEST_F(PipelineTest, OverBudgetIsPublishedAsDegraded) {
  Pipeline tight{solver, metrics, PipelineOptions{1.0}};
  test::RecordingPublisher rec;
  tight.add_publisher(rec);
  const auto m = markers(6, 1.0);
  SourceFrame f = frame_of(m, 1);
  f.rx_ns -= 5'000'000;  // received 5 ms ago: already over a 1 us budget
  tight.on_frame(f);
  ASSERT_EQ(rec.frames.size(), 1u);
  EXPECT_EQ(rec.frames[0].status, FrameStatus::Degraded);
  EXPECT_EQ(metrics.counters.frames_over_budget, 1u);
  EXPECT_EQ(metrics.counters.frames_degraded, 1u);
}

TEST_F(PipelineTest, WarmDryRunsTheLastFrameWithoutPublishingOrCounting) {
  pipeline.warm(1e6);  // before the first frame: nothing to run
  EXPECT_EQ(solver.warms, 0);
  EXPECT_EQ(out.warms, 0);
  std::vector<Marker> m = markers(6, 1.0);
  pipeline.on_frame(frame_of(m, 3));
  m = markers(6, 2.0);  // the source reuses its buffer: the dry run must not read it
  pipeline.warm(1e6);
  EXPECT_EQ(solver.warms, 1);
  ASSERT_EQ(solver.warmed_markers.size(), 6u);
  EXPECT_EQ(solver.warmed_markers[0].x, 1.0);
  EXPECT_EQ(out.warms, 1);
  EXPECT_EQ(out.warmed_seq, out.frames.back().seq);
  EXPECT_EQ(out.frames.size(), 1u);
  EXPECT_EQ(metrics.counters.frames_in, 1u);
  EXPECT_EQ(metrics.counters.frames_solved, 1u);
  EXPECT_EQ(metrics.counters.frames_published, 1u);
  EXPECT_EQ(pipeline.prewarm().lead_us, kDefaultPrewarmUs);
}

TEST(PipelineWarm, NotWhenTheSolveTakesOverItsShareOfThePeriod) {
  Metrics metrics;
  test::CopyingSolver solver{2, 3};
  solver.busy_us = 200.0;  // each solve takes at least 200 us
  test::RecordingPublisher out;
  Pipeline pipeline{solver, metrics, PipelineOptions{1e6}};
  pipeline.add_publisher(out);
  const std::vector<Marker> m = markers(6, 1.0);
  pipeline.on_frame(frame_of(m, 1));
  pipeline.warm(1000.0);  // 1 ms frames: 200 us is over 5 % of them
  EXPECT_EQ(solver.warms, 0);
  EXPECT_EQ(out.warms, 0);
  pipeline.warm(1e6);  // 1 s frames
  EXPECT_EQ(solver.warms, 1);
  EXPECT_EQ(out.warms, 1);
}

TEST(PipelineWarm, OffWhenPrewarmIsZero) {
  Metrics metrics;
  test::CopyingSolver solver{2, 3};
  test::RecordingPublisher out;
  PipelineOptions options{1e6};
  options.prewarm_us = 0.0;
  Pipeline pipeline{solver, metrics, options};
  pipeline.add_publisher(out);
  const std::vector<Marker> m = markers(6, 1.0);
  pipeline.on_frame(frame_of(m, 1));
  pipeline.warm(1e6);
  EXPECT_EQ(solver.warms, 0);
  EXPECT_EQ(out.warms, 0);
  EXPECT_FALSE(pipeline.prewarm().warm);
}

TEST(Prewarm, LeadOnlyForFramesFarEnoughApart) {
  Prewarm p{[](double) {}, 100.0};
  EXPECT_EQ(p.lead_for(8333.0), 100.0);  // 120 Hz
  EXPECT_EQ(p.lead_for(2778.0), 100.0);  // 360 Hz
  EXPECT_EQ(p.lead_for(2000.0), 100.0);  // 500 Hz
  EXPECT_EQ(p.lead_for(1000.0), 0.0);    // 1000 Hz: the caches stay warm
  Prewarm far{[](double) {}, 1000.0};
  EXPECT_EQ(far.lead_for(8333.0), 1000.0);
  EXPECT_EQ(far.lead_for(4999.0), 0.0);  // under five leads
  EXPECT_EQ(p.lead_for(0.0), 0.0);       // no period known yet
  EXPECT_EQ(Prewarm{}.lead_for(8333.0), 0.0);
}

TEST(FrameStatus, FromChainStatuses) {
  std::vector<ChainFrame> chains(2);
  chains[0].status = chains[1].status = SolveStatus::Converged;
  EXPECT_EQ(frame_status(chains, false), FrameStatus::Ok);
  EXPECT_EQ(frame_status(chains, true), FrameStatus::Degraded);
  chains[1].status = SolveStatus::Degraded;
  EXPECT_EQ(frame_status(chains, false), FrameStatus::Degraded);
  chains[1].status = SolveStatus::InvalidInput;
  EXPECT_EQ(frame_status(chains, false), FrameStatus::Partial);
  chains[0].status = SolveStatus::InvalidInput;
  EXPECT_EQ(frame_status(chains, false), FrameStatus::Invalid);
}

TEST_F(PipelineTest, MissingMarkerMakesThatChainMissingAndTheFramePartial) {
  auto m = markers(6, 1.0);
  m[4] = Marker::missing();
  pipeline.on_frame(frame_of(m, 1));
  ASSERT_EQ(out.frames.size(), 1u);
  EXPECT_EQ(out.frames[0].status, FrameStatus::Partial);
  EXPECT_EQ(out.frames[0].chains[1].status, SolveStatus::InvalidInput);
  EXPECT_EQ(out.frames[0].chains[0].status, SolveStatus::Converged);
}

}  // namespace
}  // namespace legik::server
