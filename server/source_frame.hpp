#pragma once

// What a source hands the pipeline per frame, and the publisher interface the pipeline feeds.

#include <chrono>
#include <cstdint>
#include <functional>
#include <span>

#include "protocol/marker.hpp"
#include "server/stream_types.hpp"

namespace legik::server {

//! One frame from a source. The markers are only valid during the call.
struct SourceFrame {
  std::span<const Marker> markers;  //!< metres, indexed as the source's labels
  std::int64_t source_frame = 0;    //!< the source's own frame number
  std::int64_t capture_ns = 0;      //!< source timestamp, or rx_ns
  std::int64_t rx_ns = 0;           //!< when it was received / ticked (CLOCK_REALTIME)
  bool discontinuity = false;       //!< after a seek or loop: warm starts must be forgotten
};

using FrameSink = std::function<void(const SourceFrame&)>;

//! Receives every published frame (WebSocket, UDP, recording).
class FramePublisher {
 public:
  virtual ~FramePublisher() = default;
  virtual void publish(const FrameRecord& frame) = 0;
  //! Whether publish() would now take one more frame without dropping one for a consumer that is
  //! keeping up (a replay at speed max hands over its next frame only then). Lossy outputs (UDP)
  //! never hold back.
  [[nodiscard]] virtual bool ready_for_next() const noexcept { return true; }
  //! The stream's chains changed between two frames (a subject was added: StreamInfo::chains and
  //! ::subjects grew; existing chains keep their indices). Called on the io thread before the
  //! first frame with the new chains; may allocate.
  virtual void on_stream_changed(const StreamInfo& info) { (void)info; }
};

//! Nanoseconds of CLOCK_REALTIME (the protocol's *_ns clock).
[[nodiscard]] inline std::int64_t realtime_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace legik::server
