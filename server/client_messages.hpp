#pragma once

// Client -> server messages (subscribe and source control), independent of the transport.

#include <chrono>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "server/stream_types.hpp"
#include "server/subscription.hpp"

namespace legik::server {

//! Thrown by a control that refuses to act this soon again (answered with code "rate_limited").
struct RateLimited : std::runtime_error {
  using std::runtime_error::runtime_error;
};

//! Control of a source that can be steered (replay: pause, resume, seek, speed, loop).
class SourceControl {
 public:
  virtual ~SourceControl() = default;
  //! Handles `op` with its message; returns the reply text, or nullopt when `op` is not a
  //! control op of this source. Throws std::invalid_argument naming a bad value.
  virtual std::optional<std::string> control(std::string_view op, const nlohmann::json& msg) = 0;
};

//! Live switching of the chains' algorithm/variant (solver_switch.hpp implements it).
class AlgorithmControl {
 public:
  virtual ~AlgorithmControl() = default;
  //! The reply to {"op":"algorithms"}.
  [[nodiscard]] virtual std::string algorithms() const = 0;
  //! Handles {"op":"set_algorithm",...}; returns the reply. Throws std::invalid_argument naming
  //! a bad value.
  virtual std::string set_algorithm(const nlohmann::json& msg) = 0;
};

//! A token bucket for one client's control messages (pause, resume, seek, speed, loop,
//! set_algorithm): `rate` per second on average, bursts of `burst`. Subscribe, replay and
//! algorithms (queries, cheap) are not limited.
class ControlRateLimit {
 public:
  using Clock = std::chrono::steady_clock;
  explicit ControlRateLimit(double rate = 20.0, double burst = 40.0) noexcept
      : rate_(rate), burst_(burst), tokens_(burst) {}
  //! Takes a token if there is one.
  [[nodiscard]] bool allow(Clock::time_point now) noexcept;
  [[nodiscard]] double rate() const noexcept { return rate_; }

 private:
  double rate_;
  double burst_;
  double tokens_;
  std::optional<Clock::time_point> last_;
};

//! What a client message did.
struct ClientReply {
  std::string text;         //!< the reply to send (subscribed, error, or a control reply)
  bool malformed = false;   //!< the message was not JSON (counted as malformed input)
  bool subscribed = false;  //!< `sub` was replaced
  bool rate_limited = false;  //!< a control message over the client's limit (not carried out)
};

//! Handles one text message of a client. `sub` is that client's subscription; `control` may be
//! null (a source without controls), and so may `algorithms` (no live algorithm switching).
//! `limit` (may be null: none) is that client's control-message budget: a control op over it is
//! answered {"op":"error","code":"rate_limited",...} and not carried out.
[[nodiscard]] ClientReply handle_client_message(std::string_view text, const StreamInfo& info,
                                                SourceControl* control, Subscription& sub,
                                                AlgorithmControl* algorithms = nullptr,
                                                ControlRateLimit* limit = nullptr);

}  // namespace legik::server
