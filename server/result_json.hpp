#pragma once

// Server -> client messages of the stream protocol (docs/stream-protocol.md) as compact JSON
// text. `frame` is the hot path: written with fmt::format_to into a buffer the writer keeps, so
// after the first frames it allocates nothing. The other messages are rare and return strings.

#include <string>
#include <string_view>

#include <fmt/format.h>

#include "server/stream_types.hpp"
#include "server/subscription.hpp"

namespace legik::server {

//! Serializes frames. Not thread-safe; one per publisher. The returned view is valid until the
//! next write().
class FrameWriter {
 public:
  //! The `frame` message of `frame`, filtered by `sub` (chains, joints, fields; not the rate).
  [[nodiscard]] std::string_view write(const FrameRecord& frame, const StreamInfo& info,
                                       const Subscription& sub);
  //! Bytes currently reserved by the internal buffer (for the no-allocation test).
  [[nodiscard]] std::size_t capacity() const noexcept { return buf_.capacity(); }

 private:
  fmt::memory_buffer buf_;
};

//! Appends `s` as a JSON string literal (quotes and escapes included).
void append_json_string(fmt::memory_buffer& out, std::string_view s);
//! Appends a finite number in its shortest round-trip form, or null for NaN/inf.
void append_json_number(fmt::memory_buffer& out, double v);
//! Appends a finite number rounded to 6 decimals (1 µm for metres), trailing zeros dropped
//! ("0.123457", "-1.5", "2", never "-0"), or null for NaN/inf; magnitudes of 9e9 and more as
//! append_json_number does. The frame's positions, errors and quaternions: a frame costs half
//! of what the shortest form costs (bench_frame_json), and 1 µm is far below any marker's
//! accuracy.
void append_json_micro(fmt::memory_buffer& out, double v);

//! `hello`: schema, server, session, source, up, units, chains.
[[nodiscard]] std::string hello_message(const StreamInfo& info, std::string_view server);
//! {"op":"subjects"}: every subject with its state and chains, and the full chain list (as in
//! hello), sent to every client when a subject changes state or is added.
[[nodiscard]] std::string subjects_message(const StreamInfo& info);
//! `subscribed`: the effective subscription (names resolved back from the masks).
[[nodiscard]] std::string subscribed_message(const Subscription& sub, const StreamInfo& info);
//! `error` with a machine-readable code ("bad_request", ...) and a message for humans.
[[nodiscard]] std::string error_message(std::string_view code, std::string_view message);

}  // namespace legik::server
