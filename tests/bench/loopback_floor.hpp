#pragma once

// The platform floor under bench_latency: what fanning one message out to N loopback TCP
// connections costs on this machine with no server around it. A sender writes the message to
// every connection in turn (one send() each, or split over `sender_threads` threads woken per
// tick) at `rate_hz`; `receiver_threads` threads (each an epoll loop over its share of the
// connections, as bench_latency's client threads) take the kernel's receive timestamp
// (SO_TIMESTAMPNS) of each message. Loopback only (127.0.0.1, an ephemeral port); bounded by
// warm-up + seconds.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace legik::bench {

struct FloorRun {
  std::size_t connections = 1;
  double rate_hz = 360.0;
  double seconds = 5.0;             //!< measured, after the warm-up
  double warmup_s = 0.5;
  std::size_t message_bytes = 1100;  //!< at least 8 (the send time rides in the first 8 bytes)
  std::size_t sender_threads = 1;
  std::size_t receiver_threads = 1;
};

struct FloorResult {
  //! arrival − tick start (ns) of every message in the window, per connection.
  std::vector<std::vector<std::int64_t>> per_connection;
  std::size_t sender_threads = 1;  //!< as clamped to 1..connections
  //! Every connection's samples in one vector.
  [[nodiscard]] std::vector<std::int64_t> all() const;
};

//! Runs one floor measurement. Throws std::runtime_error when a socket call fails.
[[nodiscard]] FloorResult run_floor(const FloorRun& run);

}  // namespace legik::bench
