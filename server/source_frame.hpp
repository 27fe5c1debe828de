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

//! The default lead of the dry run before a frame (docs/benchmarks.md, session 11: 100 µs gave
//! the lowest rx -> first send tail at 120 Hz of 50, 100 and 200 µs).
inline constexpr double kDefaultPrewarmUs = 100.0;
//! Sources warm only frames at least this far apart (500 Hz and below): at 1000 Hz the caches
//! stay warm from one frame to the next, and a dry run per frame would double the solve's CPU time.
inline constexpr double kPrewarmMinPeriodUs = 2000.0;
//! ... and at least this many leads apart (the dry run must end well before the frame).
inline constexpr double kPrewarmMinPeriodLeads = 5.0;
//! The dry run costs what the solve costs: it runs only while the last frame's solve took at
//! most this share of the frame period (a slow machine, a heavy solver or an instrumented build
//! would otherwise spend its idle time on it: an ASan legikd at 360 Hz went from 41 % to 78 % CPU).
inline constexpr double kPrewarmMaxSolveShare = 0.05;

//! What a source calls `lead_us` before each frame it expects (Pipeline::warm), with the frame
//! period in µs: a dry run that brings the solve's code and data into the caches. Empty `warm`:
//! never.
struct Prewarm {
  std::function<void(double period_us)> warm;
  double lead_us = 0.0;
  //! The lead for frames `period_us` apart, 0 for none (too close together, or no hook).
  [[nodiscard]] double lead_for(double period_us) const noexcept {
    return warm && lead_us > 0.0 && period_us >= kPrewarmMinPeriodUs &&
                   period_us >= kPrewarmMinPeriodLeads * lead_us
               ? lead_us
               : 0.0;
  }
};

//! Receives every published frame (WebSocket, UDP, recording).
class FramePublisher {
 public:
  virtual ~FramePublisher() = default;
  virtual void publish(const FrameRecord& frame) = 0;
  //! Whether publish() would now take one more frame without dropping one for a consumer that is
  //! keeping up (a replay at speed max hands over its next frame only then). Lossy outputs (UDP)
  //! never hold back.
  [[nodiscard]] virtual bool ready_for_next() const noexcept { return true; }
  //! A dry run of publish(): what publish() would compute for `frame` (its serialisation), into
  //! scratch, with nothing sent or recorded (Pipeline::warm). Default: nothing.
  virtual void warm(const FrameRecord& frame) noexcept { (void)frame; }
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
