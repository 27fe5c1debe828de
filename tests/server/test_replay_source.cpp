#include "server/replay_source.hpp"

#include <algorithm>
#include <deque>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/pipeline.hpp"
#include "tests/support/recording_publisher.hpp"

namespace legik::server {
namespace {

Trial ramp_trial(std::size_t frames, double rate) {
  Trial t;
  t.source = "ramp";
  t.labels = {"A"};
  t.rate = rate;
  t.first_frame = 1;
  t.frame_count = frames;
  for (std::size_t k = 0; k < frames; ++k) t.markers.push_back({static_cast<double>(k), 0.0, 0.0});
  return t;
}

struct Seen {
  std::vector<std::int64_t> frames;
  std::vector<double> x;
  int discontinuities = 0;
};

FrameSink recorder(Seen& seen) {
  return [&seen](const SourceFrame& f) {
    seen.frames.push_back(f.source_frame);
    seen.x.push_back(f.markers[0].x);
    seen.discontinuities += f.discontinuity ? 1 : 0;
  };
}

TEST(ReplaySource, PlaysEveryFrameInOrderAtTheFileRateThenEnds) {
  asio::io_context io;
  Metrics metrics;
  Seen seen;
  ReplaySource src(io, ramp_trial(40, 1000.0), {}, recorder(seen), metrics);
  src.start();
  const auto t0 = std::chrono::steady_clock::now();
  io.run();  // returns once the last frame is played (no loop)
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(src.state(), "ended");
  ASSERT_FALSE(seen.frames.empty());
  EXPECT_EQ(seen.frames.size() + metrics.counters.frames_dropped, 40u);  // late frames are skipped, counted
  EXPECT_EQ(seen.frames.back(), 40);  // first_frame 1 + index 39
  for (std::size_t i = 1; i < seen.frames.size(); ++i) EXPECT_GT(seen.frames[i], seen.frames[i - 1]);
  EXPECT_GE(elapsed, 0.038);  // paced: 39 periods of 1 ms at least
  EXPECT_EQ(seen.discontinuities, 1);  // the first frame
}

TEST(ReplaySource, LoopStartsAgainWithADiscontinuity) {
  asio::io_context io;
  Metrics metrics;
  Seen seen;
  ReplaySource src(io, ramp_trial(10, 2000.0), {1.0, true}, recorder(seen), metrics);
  src.start();
  io.run_for(std::chrono::milliseconds(30));
  src.stop();
  EXPECT_GE(seen.discontinuities, 2);
  EXPECT_EQ(src.state(), "stopped");
}

TEST(ReplaySource, ControlsPauseSeekSpeedAndLoop) {
  asio::io_context io;
  Metrics metrics;
  Seen seen;
  ReplaySource src(io, ramp_trial(100, 1000.0), {}, recorder(seen), metrics);
  src.start();
  const nlohmann::json none = nlohmann::json::object();
  auto reply = nlohmann::json::parse(*src.control("pause", none));
  EXPECT_EQ(reply["op"], "replay");
  EXPECT_EQ(reply["state"], "paused");
  io.run_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(seen.frames.empty());
  reply = nlohmann::json::parse(*src.control("seek", {{"frame", 95}}));
  EXPECT_EQ(reply["frame"], 95);
  reply = nlohmann::json::parse(*src.control("speed", {{"speed", 2.0}}));
  EXPECT_DOUBLE_EQ(reply["speed"].get<double>(), 2.0);
  reply = nlohmann::json::parse(*src.control("resume", none));
  EXPECT_EQ(reply["state"], "running");
  io.restart();  // the paused run above ran out of work
  io.run_for(std::chrono::milliseconds(200));
  ASSERT_FALSE(seen.frames.empty());
  EXPECT_EQ(seen.frames.front(), 96);  // index 95
  EXPECT_EQ(seen.x.front(), 95.0);
  EXPECT_EQ(src.state(), "ended");
  EXPECT_EQ(nlohmann::json::parse(*src.control("loop", {{"loop", true}}))["loop"], true);
  reply = nlohmann::json::parse(*src.control("replay", none));  // a status query changes nothing
  EXPECT_EQ(reply["state"], "ended");
  EXPECT_EQ(reply["frames"], 100);
  EXPECT_EQ(reply["first_frame"], 1);
  EXPECT_EQ(src.state(), "ended");
  EXPECT_FALSE(src.control("rewind", none));  // not a control op: the caller reports it
}

TEST(ReplaySource, BadControlValuesAreRejectedWithTheirName) {
  asio::io_context io;
  Metrics metrics;
  Seen seen;
  ReplaySource src(io, ramp_trial(10, 100.0), {}, recorder(seen), metrics);
  const auto message = [&](std::string_view op, const nlohmann::json& j) {
    try {
      (void)src.control(op, j);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("seek", {{"frame", 10}}), "seek target 10 is outside the trial (0 .. 9 frames)");
  EXPECT_EQ(message("seek", {{"frame", "x"}}), "'frame' must be a number");
  EXPECT_EQ(message("speed", {{"speed", 0}}), "'speed' must be in (0, 100] or \"max\", got 0");
  EXPECT_EQ(message("speed", {{"speed", "fast"}}), "'speed' must be a number or \"max\"");
  EXPECT_EQ(message("loop", {{"loop", 1}}), "'loop' must be true or false");
}

// Speed max: each frame waits for the ready predicate; none is skipped however long that takes,
// and the file's rate does not pace it (1 Hz here: paced, 200 frames would take 200 s).
TEST(ReplaySource, MaxSpeedWaitsUntilReadyAndSkipsNothing) {
  asio::io_context io;
  Metrics metrics;
  Seen seen;
  ReplaySource src(io, ramp_trial(200, 1.0), {kMaxSpeed, false}, recorder(seen), metrics);
  int checks = 0;
  src.set_ready([&checks] { return ++checks % 3 == 0; });  // busy two checks out of three
  src.start();
  io.run_for(std::chrono::seconds(60));  // returns as soon as the replay has ended
  EXPECT_EQ(src.state(), "ended");
  ASSERT_EQ(seen.frames.size(), 200u);
  for (std::size_t i = 0; i < seen.frames.size(); ++i) EXPECT_EQ(seen.frames[i], static_cast<std::int64_t>(i + 1));
  EXPECT_EQ(metrics.counters.frames_dropped, 0u);
  EXPECT_GE(checks, 3 * 200 - 2) << "every frame was handed over only after a ready check";
  const auto reply = nlohmann::json::parse(*src.control("replay", nlohmann::json::object()));
  EXPECT_EQ(reply["speed"], "max");
}

TEST(ReplaySource, PrewarmRunsOnceBeforeEachFrameThatIsNotLate) {
  asio::io_context io;
  Metrics metrics;
  std::string events;  // 'w' dry run, 'f' frame
  ReplaySource src(io, ramp_trial(10, 50.0), {}, [&events](const SourceFrame&) { events += 'f'; }, metrics);
  src.set_prewarm({[&events](double period_us) {
                     EXPECT_DOUBLE_EQ(period_us, 20000.0);  // 50 Hz
                     events += 'w';
                   },
                   2000.0});
  src.start();
  io.run_for(std::chrono::seconds(10));  // returns when the replay has ended
  EXPECT_EQ(src.state(), "ended");
  ASSERT_EQ(std::count(events.begin(), events.end(), 'f'), 10) << events;
  EXPECT_EQ(events.front(), 'f') << "the first frame is due at once: no time to warm";
  EXPECT_EQ(events.find("ww"), std::string::npos) << events;  // at most one dry run per frame
  EXPECT_EQ(events.back(), 'f') << events;                     // and none after the last
  EXPECT_GE(std::count(events.begin(), events.end(), 'w'), 5) << events;
}

TEST(ReplaySource, NoPrewarmForFramesCloseTogetherOrAtMaxSpeed) {
  for (const ReplayOptions options : {ReplayOptions{1.0, false}, ReplayOptions{kMaxSpeed, false}}) {
    asio::io_context io;
    Metrics metrics;
    int frames = 0, warms = 0;
    // 1000 Hz: a frame every 1000 us, under 2 ms (and under five leads of 500 us)
    ReplaySource src(io, ramp_trial(20, 1000.0), options, [&frames](const SourceFrame&) { ++frames; }, metrics);
    src.set_prewarm({[&warms](double) { ++warms; }, 500.0});
    src.start();
    io.run_for(std::chrono::seconds(10));
    EXPECT_EQ(frames + static_cast<int>(metrics.counters.frames_dropped), 20);
    EXPECT_EQ(warms, 0);
  }
}

TEST(ReplaySource, MaxSpeedIsAControlAndPauseStopsIt) {
  asio::io_context io;
  Metrics metrics;
  Seen seen;
  ReplaySource src(io, ramp_trial(1000, 100.0), {}, recorder(seen), metrics);
  src.start();
  auto reply = nlohmann::json::parse(*src.control("speed", {{"speed", "max"}}));
  EXPECT_EQ(reply["speed"], "max");
  (void)src.control("pause", nlohmann::json::object());
  io.run_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(seen.frames.empty()) << "paused before the first frame";
  reply = nlohmann::json::parse(*src.control("resume", nlohmann::json::object()));
  io.restart();
  io.run_for(std::chrono::seconds(60));
  EXPECT_EQ(src.state(), "ended");
  EXPECT_EQ(seen.frames.size(), 1000u);
  reply = nlohmann::json::parse(*src.control("speed", {{"speed", 2}}));
  EXPECT_DOUBLE_EQ(reply["speed"].get<double>(), 2.0);
}

// A consumer that takes a frame every 50 us from a queue of 4 (as a WebSocket client that reads
// slower than the server solves): a frame published into a full queue is lost.
class SlowConsumer final : public FramePublisher {
 public:
  explicit SlowConsumer(asio::io_context& io) : timer_(io) { drain(); }
  void publish(const FrameRecord& frame) override {
    if (queue_.size() == kCapacity) {
      ++lost;
      return;
    }
    queue_.push_back(frame.source_frame);
  }
  [[nodiscard]] bool ready_for_next() const noexcept override { return queue_.size() < kCapacity; }
  void stop() { stopped_ = true; }
  std::vector<std::int64_t> taken;
  int lost = 0;

 private:
  static constexpr std::size_t kCapacity = 4;
  void drain() {
    if (stopped_) return;
    timer_.expires_after(std::chrono::microseconds(50));
    timer_.async_wait([this](boost::system::error_code ec) {
      if (ec) return;
      if (!queue_.empty()) {
        taken.push_back(queue_.front());
        queue_.pop_front();
      }
      drain();
    });
  }
  asio::steady_timer timer_;
  std::deque<std::int64_t> queue_;
  bool stopped_ = false;
};

TEST(ReplaySource, MaxSpeedThroughThePipelineDeliversEveryFrameToASlowConsumer) {
  asio::io_context io;
  Metrics metrics;
  test::CopyingSolver solver{1, 1};
  Pipeline pipeline{solver, metrics, PipelineOptions{1e6}};
  SlowConsumer consumer(io);
  pipeline.add_publisher(consumer);
  ReplaySource src(io, ramp_trial(300, 100.0), {kMaxSpeed, false},
                   [&pipeline](const SourceFrame& f) { pipeline.on_frame(f); }, metrics);
  src.set_ready([&pipeline] { return pipeline.ready_for_next(); });
  src.start();
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (consumer.taken.size() < 300 && std::chrono::steady_clock::now() < end) {
    io.run_for(std::chrono::milliseconds(10));
  }
  consumer.stop();
  EXPECT_EQ(src.state(), "ended");
  EXPECT_EQ(consumer.lost, 0);
  ASSERT_EQ(consumer.taken.size(), 300u);
  for (std::size_t i = 0; i < 300; ++i) EXPECT_EQ(consumer.taken[i], static_cast<std::int64_t>(i + 1));
  EXPECT_EQ(metrics.counters.frames_dropped, 0u);
  EXPECT_EQ(metrics.counters.frames_published, 300u);
}

TEST(ReplaySpeed, ParsesFactorsAndMaxAndNamesWhatIsWrong) {
  EXPECT_EQ(parse_speed("max", "--speed"), kMaxSpeed);
  EXPECT_DOUBLE_EQ(parse_speed("2.5", "--speed"), 2.5);
  for (const char* bad : {"0", "101", "fast", "2x", "", "-1"}) {
    try {
      (void)parse_speed(bad, "--speed");
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()),
                std::string("--speed: speed must be a number in (0, 100] or max, got '") + bad + "'");
    }
  }
  EXPECT_EQ(speed_json(kMaxSpeed), "max");
  EXPECT_EQ(speed_json(4.0), 4.0);
}

TEST(ReplaySource, RejectsAnEmptyTrial) {
  asio::io_context io;
  Metrics metrics;
  Seen seen;
  EXPECT_THROW(ReplaySource(io, ramp_trial(0, 100.0), {}, recorder(seen), metrics), std::invalid_argument);
  Trial no_rate = ramp_trial(3, 0.0);
  EXPECT_THROW(ReplaySource(io, std::move(no_rate), {}, recorder(seen), metrics), std::invalid_argument);
}

}  // namespace
}  // namespace legik::server
