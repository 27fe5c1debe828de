#pragma once

// What the app holds as its source: replay/synthetic (server/replay_source.hpp) or live NatNet
// (server/natnet_source.hpp). Frames go to the FrameSink given at construction.

#include <string>

#include "server/client_messages.hpp"

namespace legik::server {

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual void start() = 0;
  virtual void stop() noexcept = 0;
  //! For /health: "running", "paused", "ended", "stopped", "connecting", "calibrating", ...
  [[nodiscard]] virtual std::string state() const = 0;
  //! The WebSocket control ops the source takes, or null when it takes none.
  [[nodiscard]] virtual SourceControl* control() noexcept { return nullptr; }
};

}  // namespace legik::server
