#pragma once

// NATS output (docs/scale.md): every published frame as the legik/1 `frame` JSON a default
// WebSocket subscription gets, on `<prefix>.frame` (fire-and-forget); the hello a WebSocket
// client gets, as the answer to a request on `<prefix>.hello` and published there when it
// changes; the stats message on `<prefix>.stats` once a second. The pipeline only copies the
// serialised frame into a NatsHandoff; a sender thread publishes through libnats (whose own
// threads read, flush and reconnect). While the broker is away or slow, frames are dropped and
// counted; libnats retries the connection forever (also when the broker is not there at start),
// and where libnats gives a connection up for good (a server that never completes the handshake)
// the sender thread dials again.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "server/metrics.hpp"
#include "server/nats_handoff.hpp"
#include "server/result_json.hpp"
#include "server/server_config.hpp"
#include "server/source_frame.hpp"

namespace legik::server {

//! A serialised frame larger than this is dropped (counted as an error); frames are ~1-4 KB.
inline constexpr std::size_t kNatsMaxFrameBytes = 64 * 1024;

//! `legik.<host>.<session>` with the host name reduced to a subject token ([A-Za-z0-9_-]).
[[nodiscard]] std::string default_nats_prefix(const std::string& session);

//! What the sender thread and libnats' callbacks count (read on the io thread).
struct NatsCounters {
  std::atomic<std::uint64_t> published{0};
  std::atomic<std::uint64_t> errors{0};
  std::atomic<std::uint64_t> dropped{0};  //!< frames not published while disconnected
  std::atomic<std::uint64_t> reconnects{0};
  std::atomic<bool> connected{false};
};

class NatsPublisher final : public FramePublisher {
 public:
  //! Connects (or starts retrying) and starts the sender thread; `every` publishes frames whose
  //! seq is a multiple of it; `hello` is answered from the start. Throws std::runtime_error when
  //! libnats refuses the options (e.g. an unreadable CA file).
  NatsPublisher(const StreamInfo& info, Metrics& metrics, const NatsOutputConfig& config, std::string prefix,
                std::uint64_t every, std::string hello);
  ~NatsPublisher() override;
  NatsPublisher(const NatsPublisher&) = delete;
  NatsPublisher& operator=(const NatsPublisher&) = delete;

  //! io thread: serialises and hands over; never blocks, allocates nothing once warm.
  void publish(const FrameRecord& frame) override;
  //! Holds a replay at speed max back while connected and the hand-off is full.
  [[nodiscard]] bool ready_for_next() const noexcept override;
  //! io thread: the hello answered from now on; published on `<prefix>.hello`.
  void set_hello(std::string hello);
  //! io thread, once a second: published on `<prefix>.stats`.
  void publish_stats(std::string stats);
  //! io thread: copies the counters into `c` (legik_nats_*).
  void update_counters(Counters& c) const noexcept;
  [[nodiscard]] const std::string& prefix() const noexcept { return prefix_; }


 private:
  struct Connection;  // libnats' objects and callbacks (nats_publisher.cpp)
  void run_sender();
  void set_pending_hello_from_current();  //!< publish the hello again (after a (re)connect)

  const StreamInfo& info_;
  Metrics& metrics_;
  std::string prefix_;
  std::string frame_subject_, hello_subject_, stats_subject_;
  std::uint64_t every_;
  FrameWriter writer_;
  Subscription all_;
  NatsHandoff handoff_;
  NatsCounters counts_;
  std::mutex control_mutex_;  //!< guards the three strings below (io thread, sender, libnats)
  std::string hello_;
  std::string pending_hello_, pending_stats_;
  std::unique_ptr<Connection> connection_;
  std::atomic<bool> stop_{false};
  std::thread sender_;
};

}  // namespace legik::server
