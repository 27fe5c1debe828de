#pragma once

// Client -> server messages (subscribe and source control), independent of the transport.

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "server/stream_types.hpp"
#include "server/subscription.hpp"

namespace legik::server {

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

//! What a client message did.
struct ClientReply {
  std::string text;         //!< the reply to send (subscribed, error, or a control reply)
  bool malformed = false;   //!< the message was not JSON (counted as malformed input)
  bool subscribed = false;  //!< `sub` was replaced
};

//! Handles one text message of a client. `sub` is that client's subscription; `control` may be
//! null (a source without controls), and so may `algorithms` (no live algorithm switching).
[[nodiscard]] ClientReply handle_client_message(std::string_view text, const StreamInfo& info,
                                                SourceControl* control, Subscription& sub,
                                                AlgorithmControl* algorithms = nullptr);

}  // namespace legik::server
