#pragma once

// Replays a Trial (C3D/TRC file or the synthetic trial) in real time from its rate, paced by a
// steady_timer on the io_context thread, with speed, loop, pause/resume and seek controls.
//
// Speed max (kMaxSpeed) is not paced by a clock: the next frame is handed over only when the
// previous one has been solved and published and every output would take one more frame without
// dropping it for a consumer that keeps up (Pipeline::ready_for_next), as fast as that allows.
// No frame is skipped, whatever the machine's load; a WebSocket client that stops reading stops
// holding the replay back after kReplayStallTimeout and drops frames as in real time.

#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include <boost/asio/steady_timer.hpp>

#include "protocol/trial.hpp"
#include "server/client_messages.hpp"
#include "server/frame_source.hpp"
#include "server/metrics.hpp"
#include "server/net.hpp"
#include "server/replay_speed.hpp"
#include "server/source_frame.hpp"

namespace legik::server {

struct ReplayOptions {
  double speed = 1.0;  //!< playback speed factor, (0, 100], or kMaxSpeed
  bool loop = false;   //!< start again after the last frame
};

class ReplaySource final : public FrameSource, public SourceControl {
 public:
  //! `trial` must have frames and a rate > 0 (std::invalid_argument otherwise, naming the file).
  ReplaySource(asio::io_context& io, Trial trial, ReplayOptions options, FrameSink sink,
               Metrics& metrics);
  //! What speed max waits for before each frame (Pipeline::ready_for_next); without it, max
  //! hands frames over one per io_context turn.
  void set_ready(std::function<bool()> ready) { ready_ = std::move(ready); }
  //! Calls `prewarm.warm` lead_for(period) before each frame is due (not at speed max, and not
  //! for a frame that is already late).
  void set_prewarm(Prewarm prewarm) { prewarm_ = std::move(prewarm); }

  void start() override;
  void stop() noexcept override;
  [[nodiscard]] const Trial& trial() const noexcept { return trial_; }
  //! "running", "paused", "ended" or "stopped".
  [[nodiscard]] std::string state() const override;
  [[nodiscard]] SourceControl* control() noexcept override { return this; }
  //! pause, resume, seek {"frame": index | "time_s": seconds}, speed {"speed": x | "max"}, loop {"loop": b},
  //! replay (a status query). Each answers {"op":"replay","state":...,"frame":next index,...}.
  std::optional<std::string> control(std::string_view op, const nlohmann::json& msg) override;

 private:
  using Clock = std::chrono::steady_clock;
  void anchor(std::size_t frame);
  void schedule();
  void wait();  //!< on_tick() when the timer expires (not when it is cancelled)
  void on_tick();
  void deliver(std::size_t k);  //!< hands frame k to the sink; advances, loops or ends
  [[nodiscard]] Clock::time_point due_time(std::size_t frame) const;
  //! Microseconds between two frames at the current speed (not max).
  [[nodiscard]] double period_us() const noexcept { return 1e6 / (trial_.rate * options_.speed); }
  [[nodiscard]] std::string state_message() const;

  asio::steady_timer timer_;
  Trial trial_;
  ReplayOptions options_;
  FrameSink sink_;
  std::function<bool()> ready_;
  Prewarm prewarm_;
  bool warm_pending_ = false;  //!< the armed timer is the dry run's, before next_ is due
  Metrics& metrics_;
  std::size_t next_ = 0;             //!< next frame index to deliver
  std::size_t anchor_frame_ = 0;     //!< pacing: anchor_frame_ is due at anchor_time_
  Clock::time_point anchor_time_{};
  bool running_ = false;
  bool paused_ = false;
  bool ended_ = false;
  bool discontinuity_ = true;
};

}  // namespace legik::server
