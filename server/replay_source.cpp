#include "server/replay_source.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace legik::server {
namespace {

constexpr auto kMaxLag = std::chrono::milliseconds(100);
// Speed max: how soon a replay whose outputs are not ready looks again.
constexpr auto kMaxSpeedPoll = std::chrono::microseconds(200);

double number(const nlohmann::json& msg, const char* key) {
  const auto it = msg.find(key);
  if (it == msg.end() || !it->is_number()) {
    throw std::invalid_argument(fmt::format("'{}' must be a number", key));
  }
  return it->get<double>();
}

}  // namespace

ReplaySource::ReplaySource(asio::io_context& io, Trial trial, ReplayOptions options,
                           FrameSink sink, Metrics& metrics)
    : timer_(io), trial_(std::move(trial)), options_(options), sink_(std::move(sink)),
      metrics_(metrics) {
  if (trial_.frame_count == 0) throw std::invalid_argument(trial_.source + ": no frames to replay");
  if (!(trial_.rate > 0.0)) throw std::invalid_argument(trial_.source + ": frame rate must be > 0");
  if (!valid_speed(options_.speed)) {
    throw std::invalid_argument(fmt::format("speed must be in (0, 100] or max, got {}", options_.speed));
  }
}

void ReplaySource::start() {
  running_ = true;
  anchor(next_);
  schedule();
}

void ReplaySource::stop() noexcept {
  running_ = false;
  timer_.cancel();
}

std::string ReplaySource::state() const {
  if (!running_) return "stopped";
  if (ended_) return "ended";
  return paused_ ? "paused" : "running";
}

void ReplaySource::anchor(std::size_t frame) {
  anchor_frame_ = frame;
  anchor_time_ = Clock::now();
}

ReplaySource::Clock::time_point ReplaySource::due_time(std::size_t frame) const {
  const double seconds =
      static_cast<double>(frame - anchor_frame_) / (trial_.rate * options_.speed);
  return anchor_time_ + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(seconds));
}

void ReplaySource::schedule() {
  if (!running_ || paused_ || ended_) return;
  if (is_max_speed(options_.speed)) {
    // A timer that is already due (not a post), so that pause, seek and stop cancel a pending
    // hand-over. It completes after the frame just delivered was solved (the pipeline solves in
    // the sink call) and after the handlers that delivery queued (its writes).
    timer_.expires_at(Clock::time_point::min());
  } else {
    const auto due = due_time(next_);
    const auto lead = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double, std::micro>(prewarm_.lead_for(period_us())));
    warm_pending_ = lead.count() > 0 && Clock::now() < due - lead;
    timer_.expires_at(warm_pending_ ? due - lead : due);
  }
  wait();
}

void ReplaySource::wait() {
  timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) on_tick();
  });
}

void ReplaySource::on_tick() {
  if (is_max_speed(options_.speed)) {
    if (ready_ && !ready_()) {  // an output is still busy with earlier frames: look again shortly
      timer_.expires_after(kMaxSpeedPoll);
      return wait();
    }
    return deliver(next_);
  }
  if (warm_pending_) {
    warm_pending_ = false;
    prewarm_.warm(period_us());
    timer_.expires_at(due_time(next_));
    return wait();
  }
  // A late wake-up delivers the frames it missed one by one (the next timer is already due);
  // only when the replay fell more than kMaxLag behind does the newest due frame win, and the
  // skipped ones are counted as dropped.
  std::size_t k = next_;
  if (Clock::now() - due_time(next_) > kMaxLag) {
    const double elapsed = std::chrono::duration<double>(Clock::now() - anchor_time_).count();
    const auto due = anchor_frame_ + static_cast<std::size_t>(
                                         std::max(0.0, elapsed * trial_.rate * options_.speed));
    k = std::min(std::max(next_, due), trial_.frame_count - 1);
    metrics_.counters.frames_dropped += k - next_;
  }
  deliver(k);
}

void ReplaySource::deliver(std::size_t k) {
  SourceFrame f;
  f.markers = trial_.frame(k);
  f.source_frame = trial_.first_frame + static_cast<std::int64_t>(k);
  f.discontinuity = discontinuity_;
  discontinuity_ = false;
  next_ = k + 1;
  if (next_ >= trial_.frame_count) {
    if (!options_.loop) {
      ended_ = true;
    } else {
      next_ = 0;
      discontinuity_ = true;
      // The first frame of the next loop is due one period after the last one.
      anchor_time_ = due_time(trial_.frame_count);
      anchor_frame_ = 0;
    }
  }
  // The next tick is armed first: re-arming the timer is a system call that would otherwise
  // sit between this frame's receipt and its solve.
  schedule();
  f.rx_ns = realtime_ns();
  f.capture_ns = f.rx_ns;
  sink_(f);
}

std::optional<std::string> ReplaySource::control(std::string_view op, const nlohmann::json& msg) {
  if (op == "pause") {
    paused_ = true;
    timer_.cancel();
  } else if (op == "resume") {
    if (paused_ || ended_) {
      paused_ = false;
      if (ended_) {
        ended_ = false;
        next_ = 0;
        discontinuity_ = true;
      }
      anchor(next_);
      schedule();
    }
  } else if (op == "seek") {
    double frame = 0.0;
    if (msg.contains("time_s")) {
      frame = std::floor(number(msg, "time_s") * trial_.rate);
    } else {
      frame = number(msg, "frame");
    }
    if (!(frame >= 0.0 && frame < static_cast<double>(trial_.frame_count))) {
      throw std::invalid_argument(
          fmt::format("seek target {} is outside the trial (0 .. {} frames)", frame, trial_.frame_count - 1));
    }
    next_ = static_cast<std::size_t>(frame);
    ended_ = false;
    discontinuity_ = true;
    timer_.cancel();
    anchor(next_);
    schedule();
  } else if (op == "speed") {
    const auto it = msg.find("speed");
    double speed = 0.0;
    if (it != msg.end() && it->is_string() && it->get_ref<const std::string&>() == "max") {
      speed = kMaxSpeed;
    } else {
      if (it == msg.end() || !it->is_number()) throw std::invalid_argument("'speed' must be a number or \"max\"");
      speed = it->get<double>();
      if (!(speed > 0.0 && speed <= 100.0)) {
        throw std::invalid_argument(fmt::format("'speed' must be in (0, 100] or \"max\", got {}", speed));
      }
    }
    options_.speed = speed;
    timer_.cancel();
    anchor(next_);
    schedule();
  } else if (op == "replay") {
    // a status query: the reply below, nothing changes
  } else if (op == "loop") {
    const auto it = msg.find("loop");
    if (it == msg.end() || !it->is_boolean()) throw std::invalid_argument("'loop' must be true or false");
    options_.loop = it->get<bool>();
  } else {
    return std::nullopt;
  }
  return state_message();
}

std::string ReplaySource::state_message() const {
  const nlohmann::json j = {{"op", "replay"},
                            {"state", state()},
                            {"frame", next_},
                            {"frames", trial_.frame_count},
                            {"first_frame", trial_.first_frame},
                            {"rate_hz", trial_.rate},
                            {"speed", speed_json(options_.speed)},
                            {"loop", options_.loop}};
  return j.dump();
}

}  // namespace legik::server
