#pragma once

// The WebSocket clients of bench_latency: N clients of legikd's /stream on one thread, each
// timestamping every frame on arrival. Boost.Beast is confined to latency_client.cpp.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace legik::bench {

//! Latencies (nanoseconds) of the frames one client received inside the measuring window.
struct ClientRecord {
  std::vector<std::int64_t> server_ns;  //!< pub_ns - rx_ns (the frame's own stage times)
  std::vector<std::int64_t> client_ns;  //!< receive - pub_ns
  std::vector<std::int64_t> total_ns;   //!< receive - rx_ns
  std::uint64_t frames = 0;             //!< frames received in the window
  std::uint64_t seq_gaps = 0;           //!< frames missing between consecutive seq (this client skipped)
  std::uint64_t source_gaps = 0;        //!< source frames missing between consecutive frames (server skipped)
  bool connected = false;
  std::string error;                    //!< empty unless the client failed
};

struct ClientRun {
  std::string host = "127.0.0.1";
  unsigned short port = 0;
  std::size_t clients = 1;
  std::chrono::milliseconds warmup{1000};   //!< after every client is connected, not measured
  std::chrono::milliseconds measure{5000};  //!< the measuring window
};

//! Connects `run.clients` clients, waits for all of them, then measures; returns one record per
//! client. `on_window_start` runs when the window opens. Bounded: gives up connecting after 10 s
//! and returns at most 2 s after the window.
[[nodiscard]] std::vector<ClientRecord> run_clients(const ClientRun& run,
                                                    const std::function<void()>& on_window_start);

//! The fields of a `frame` message the bench reads, found without a full JSON parse.
struct FrameFields {
  std::uint64_t seq = 0;
  std::int64_t source_frame = 0;
  std::int64_t rx_ns = 0;
  std::int64_t pub_ns = 0;
};
//! False when `text` is not a frame message or lacks one of the fields.
[[nodiscard]] bool parse_frame_fields(std::string_view text, FrameFields& out) noexcept;

}  // namespace legik::bench
