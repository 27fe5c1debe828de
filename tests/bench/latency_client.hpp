#pragma once

// The WebSocket clients of bench_latency: N clients of legikd's /stream (a minimal RFC 6455
// client of its own), spread over T threads with one epoll loop each (T = 1: one client process
// holding every connection; T = N: a thread per client). With `nats_subject` set they are NATS
// subscribers instead (bench_nats): the NATS text protocol (INFO, CONNECT, SUB, PING/PONG, MSG)
// to a broker, one subscription each. Every frame gets two arrival times:
//   arrival  the kernel's receive timestamp of the client socket (SO_TIMESTAMPNS): when the
//            bytes reached the client's TCP stack, before the client thread was woken;
//   read     CLOCK_REALTIME right after recvmsg returned in the client thread: arrival plus the
//            client's own wake-up and scheduling.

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
  std::vector<std::int64_t> server_ns;      //!< pub_ns - rx_ns (the frame's own stage times)
  std::vector<std::int64_t> client_ns;      //!< arrival - pub_ns
  std::vector<std::int64_t> total_ns;       //!< arrival - rx_ns
  std::vector<std::int64_t> read_total_ns;  //!< read - rx_ns (includes the client's wake-up)
  std::uint64_t frames = 0;                 //!< frames received in the window
  std::uint64_t bytes = 0;                  //!< their message bytes
  std::uint64_t seq_gaps = 0;               //!< frames missing between consecutive seq (this client skipped)
  std::uint64_t source_gaps = 0;            //!< source frames missing between consecutive frames (server skipped)
  std::uint64_t no_timestamp = 0;           //!< frames whose read carried no kernel timestamp (read time used)
  bool connected = false;
  std::string error;                        //!< empty unless the client failed
};

struct ClientRun {
  std::string host = "127.0.0.1";
  unsigned short port = 0;
  std::size_t clients = 1;
  std::size_t threads = 1;                  //!< client threads (clamped to 1..clients)
  std::chrono::milliseconds warmup{1000};   //!< after every client is connected, not measured
  std::chrono::milliseconds measure{5000};  //!< the measuring window
  std::string nats_subject;                 //!< non-empty: NATS subscribers of this subject (may be a wildcard)
};

//! Connects `run.clients` clients, waits for all of them, then measures; returns one record per
//! client. `on_window_start` runs (on the calling thread) when the window opens. Bounded: gives
//! up connecting after 10 s and returns at most 2 s after the window.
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

//! One message of the NATS text protocol parsed from the front of a byte stream (server side).
struct NatsMessage {
  enum class Kind { msg, ping, pong, ok, err, info, other };
  Kind kind = Kind::other;
  std::string_view payload;  //!< MSG: the message; err/info/other: the line after the verb
  std::size_t size = 0;      //!< bytes to consume
};
//! Parses one protocol message at the front of `bytes`. Returns 0 when more bytes are needed,
//! -1 when a MSG line is malformed or its payload is over `max_payload`, 1 with `out` filled.
[[nodiscard]] int parse_nats_message(std::string_view bytes, std::size_t max_payload, NatsMessage& out) noexcept;

//! One server-to-client WebSocket frame parsed from the front of a byte stream.
struct WsFrame {
  int opcode = 0;           //!< 1 text, 2 binary, 8 close, 9 ping, 10 pong, 0 continuation
  bool fin = true;
  std::string_view payload;
  std::size_t size = 0;     //!< header + payload bytes to consume
};
//! Parses one unmasked frame at the front of `bytes`. Returns 0 when more bytes are needed,
//! -1 when the frame is malformed (masked, reserved bits, a 64-bit length over `max_payload`),
//! 1 with `out` filled otherwise.
[[nodiscard]] int parse_ws_frame(std::string_view bytes, std::size_t max_payload, WsFrame& out) noexcept;

}  // namespace legik::bench
