#include "server/replay_source.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
  EXPECT_EQ(message("speed", {{"speed", 0}}), "'speed' must be in (0, 100], got 0");
  EXPECT_EQ(message("loop", {{"loop", 1}}), "'loop' must be true or false");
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
