#pragma once

// Server counters and fixed-bucket latency histograms; Prometheus text for GET /metrics and the
// once-a-second `stats` message. Single-threaded (the io_context thread): plain integers, no
// atomics, no allocation when recording.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "server/stream_types.hpp"

namespace legik::server {

//! A latency histogram in microseconds with fixed bucket bounds (1-1.5-2-3-5-7 per decade,
//! 1 µs .. 10 s, plus overflow). Percentiles interpolate inside a bucket; max is exact.
class LatencyHistogram {
 public:
  static constexpr std::size_t kBuckets = 43;  //!< 42 finite bounds + overflow
  //! Upper bound of bucket i in microseconds (+inf for the last).
  [[nodiscard]] static double bound(std::size_t i) noexcept;

  void record(double us) noexcept;
  void reset() noexcept { *this = LatencyHistogram{}; }
  //! q in [0, 1]; 0 when empty.
  [[nodiscard]] double quantile(double q) const noexcept;
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] double sum() const noexcept { return sum_; }
  [[nodiscard]] double max() const noexcept { return max_; }
  [[nodiscard]] std::uint64_t bucket_count(std::size_t i) const noexcept { return counts_[i]; }

 private:
  std::array<std::uint64_t, kBuckets> counts_{};
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
  double max_ = 0.0;
};

//! A NatNet server's counters (server/natnet_server.hpp): legikd's `outputs.natnet`, natnet-sim.
struct NatNetServerStats {
  std::uint64_t packets = 0;          //!< datagrams sent: frames and command replies
  std::uint64_t frames = 0;           //!< frames sent (one per client in unicast, one per group)
  std::uint64_t requests = 0;         //!< command datagrams that parsed
  std::uint64_t bad_requests = 0;     //!< command datagrams that did not parse (garbage, truncated)
  std::uint64_t send_errors = 0;      //!< sends that failed (refused, would block)
  std::uint64_t clients = 0;          //!< clients connected now (gauge)
  std::uint64_t clients_timed_out = 0;  //!< clients dropped after their keep-alive timeout
};

//! Totals since start (counters only go up; `clients` is a gauge).
struct Counters {
  std::uint64_t frames_in = 0;         //!< frames received from the source
  std::uint64_t frames_solved = 0;     //!< frames that went through the solver
  std::uint64_t frames_published = 0;  //!< frames handed to the publishers (seq count)
  std::uint64_t frames_dropped = 0;    //!< frames the source skipped (a replay more than kMaxLag behind)
  std::uint64_t frames_degraded = 0;   //!< published frames with status degraded (incl. over budget)
  std::uint64_t frames_over_budget = 0;
  std::uint64_t malformed_input = 0;   //!< unparsable source packets and bad client messages
  std::uint64_t clients = 0;           //!< WebSocket clients connected now
  std::uint64_t clients_total = 0;     //!< WebSocket clients accepted since start
  std::uint64_t clients_rejected = 0;  //!< refused: limit, origin, subprotocol
  std::uint64_t http_rejected_host = 0;        //!< requests refused for their Host header (421)
  std::uint64_t http_connections_rejected = 0; //!< connections closed at accept (HTTP limits)
  std::uint64_t client_rate_limited = 0; //!< control messages refused as too frequent (not carried out)
  std::uint64_t client_drops = 0;      //!< frames dropped from slow clients' queues (all clients)
  std::uint64_t udp_datagrams = 0;     //!< datagrams sent
  std::uint64_t udp_errors = 0;        //!< datagram sends that failed
  std::uint64_t vmc_packets = 0;       //!< VMC (OSC) packets sent: bundles, or plain messages
  std::uint64_t vmc_errors = 0;        //!< VMC sends that failed (refused, would block)
  std::uint64_t nats_published = 0;    //!< NATS messages published: frames, hello, stats, hello replies
  std::uint64_t nats_dropped = 0;      //!< frames not published: hand-off full (broker slow) or broker away
  std::uint64_t nats_errors = 0;       //!< NATS publishes that failed and asynchronous client errors
  std::uint64_t nats_reconnects = 0;   //!< NATS reconnections after a lost connection
  std::uint64_t nats_connected = 0;    //!< 1 while connected to the NATS broker (gauge)
  std::uint64_t natnet_malformed = 0;  //!< NatNet datagrams unparsable or from another host
  std::uint64_t natnet_kernel_drops = 0; //!< NatNet datagrams the kernel dropped (socket buffer full)
  std::uint64_t natnet_handshakes = 0; //!< NatNet SERVERINFO answers (connects and reconnects)
  std::uint64_t natnet_model_defs = 0; //!< NatNet model definitions received
  NatNetServerStats natnet_server{};  //!< outputs.natnet (legikd as a NatNet server)
  std::uint64_t record_frames = 0;     //!< frames in the recording (last completed flush)
  std::uint64_t record_dropped = 0;    //!< frames not recorded (buffer full while writing, backlog)
  std::uint64_t record_errors = 0;     //!< recording flushes that failed (disk errors)
};

//! One connected client as /metrics shows it.
struct ClientStats {
  std::uint64_t id = 0;
  std::uint64_t sent = 0;
  std::uint64_t dropped = 0;
};

//! One active output besides the WebSocket stream, as the dashboard and /metrics list it.
struct OutputInfo {
  std::string kind;                  //!< "udp", "vmc", "natnet", "nats", "recording"
  std::vector<std::string> targets;  //!< where it sends (or, for a server, where it listens)
  //! Its packets (datagrams, frames) sent and failed sends (may be null): counters of the
  //! Metrics that lists it (which is never copied).
  const std::uint64_t* packets = nullptr;
  const std::uint64_t* errors = nullptr;
};

//! One subject's figures: its state and its chains' per-frame solves by status.
struct SubjectCounters {
  std::string name;  //!< SubjectInfo::name ("" for the one unnamed subject)
  SubjectState state = SubjectState::Calibrating;
  std::uint64_t converged = 0;      //!< chain frames solved within tolerance
  std::uint64_t degraded = 0;       //!< chain frames solved as degraded
  std::uint64_t missing_input = 0;  //!< chain frames not solved: inputs missing, or still calibrating
};

//! Everything the server measures. Owned by the app, shared by reference (io_context thread).
struct Metrics {
  Counters counters;
  std::vector<OutputInfo> outputs;  //!< set up once at start
  LatencyHistogram solve_us;         //!< since start
  LatencyHistogram total_us;         //!< since start (rx -> publish)
  LatencyHistogram window_solve_us;  //!< the current second
  LatencyHistogram window_total_us;
  LatencyHistogram last_solve_us;    //!< the last complete second (stats, status line)
  LatencyHistogram last_total_us;
  LatencyHistogram record_flush_us;  //!< recording: each flush (write + fdatasync), writer thread
  //! Since start: receipt to the frame's first WebSocket send, as it is issued (solved and
  //! serialised for the first client that wants it; the kernel's own sendmsg time, which the bare
  //! floor pays too, is not in it). Only where sessions write on the io thread (no sender
  //! threads, ws_senders.hpp).
  LatencyHistogram first_send_us;

  //! Per subject (StreamInfo::subjects order); empty until set_subjects.
  std::vector<SubjectCounters> subjects;

  void record_latency(double solve, double total) noexcept;
  //! Called once a second: the current window becomes the last one.
  void roll_window() noexcept;
  //! Takes the stream's subjects (names, states, which chain is whose): at start, when a subject
  //! is added (existing subjects keep their counts) and when a state changes. Allocates only
  //! when the subject names change.
  void set_subjects(const StreamInfo& info);
  //! Counts each chain's status for its subject (chains beyond those set_subjects saw are not
  //! counted). Never allocates.
  void count_subject_chains(const std::vector<ChainFrame>& chains) noexcept;

 private:
  static constexpr std::uint8_t kNoSubject = 0xff;
  std::array<std::uint8_t, kMaxChains> chain_subject_ = filled_no_subject();  //!< index into subjects
  static constexpr std::array<std::uint8_t, kMaxChains> filled_no_subject() noexcept {
    std::array<std::uint8_t, kMaxChains> a{};
    a.fill(kNoSubject);
    return a;
  }
};

//! Prometheus text exposition format (version 0.0.4) of `m` and the connected clients.
[[nodiscard]] std::string prometheus_text(const Metrics& m, std::span<const ClientStats> clients);

//! The `stats` message for one client (its own sent/dropped counts included), with each
//! subject's state and chain-solve counts (`subjects`).
[[nodiscard]] std::string stats_message(const Metrics& m, const ClientStats& you);

//! One log line: rates, drops, clients and latency of the last second.
//! `since` are the counters `seconds` ago (the status interval): rates are per second.
[[nodiscard]] std::string status_line(const Metrics& m, const Counters& since, double seconds = 1.0);

}  // namespace legik::server
