#pragma once

// What the HTTP and WebSocket sessions share: the stream description, metrics, the client
// registry, the source's controls and the options. Owned by the app; outlives every session.
// io_context thread only, except the atomics (sender threads, ws_senders.hpp, touch those).

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "server/client_messages.hpp"
#include "server/metrics.hpp"
#include "server/net.hpp"
#include "server/stream_types.hpp"
#include "server/ws_publisher.hpp"

namespace legik::server {

class SenderThreads;

struct WsOptions {
  std::size_t queue_limit = 8;            //!< frames queued per client before the oldest is dropped
  std::size_t max_clients = 64;           //!< WebSocket clients at once; more get HTTP 503
  std::size_t max_message = 64 * 1024;    //!< bytes of one incoming message; more closes with 1009
  //! SO_SNDBUF of each client socket in bytes; 0 = the system's (auto-tuned). Small values make
  //! a slow client hit the drop-oldest queue sooner instead of buffering stale frames in the kernel.
  std::size_t send_buffer = 0;
  //! A message for a client with nothing queued or in flight goes to its socket at once, one
  //! non-blocking sendmsg (ws_session.cpp); false: always through Beast's async_write.
  bool direct_write = true;
  //! A client that sent nothing for this long is pinged; one silent for twice this, dropped.
  std::chrono::milliseconds keepalive{150'000};
  //! Origins allowed to open /stream. Empty: only the same host as the Host header (and clients
  //! that send no Origin, i.e. non-browser clients); "*" allows any.
  std::vector<std::string> allowed_origins;
  //! Host header names served besides IP literals and localhost; "*" any (DNS rebinding).
  std::vector<std::string> allowed_hosts;
  std::size_t max_http_connections = 256;  //!< plain HTTP connections at once; more are closed
  std::size_t max_http_per_address = 64;   //!< of those, from one client address
};

struct ServerContext {
  ServerContext(asio::io_context& io_context, const StreamInfo& stream, Metrics& m,
                WsPublisher& clients, SourceControl* source_control)
      : io(io_context), info(stream), metrics(m), publisher(clients), control(source_control) {}

  asio::io_context& io;
  const StreamInfo& info;
  Metrics& metrics;
  WsPublisher& publisher;
  SourceControl* control;                  //!< null for sources without controls
  AlgorithmControl* algorithms = nullptr;  //!< null: no live algorithm switching
  WsOptions options{};
  std::string server_name;                 //!< "legikd 0.1.0"
  SharedText hello;                        //!< the hello message, serialized once
  std::function<std::string()> source_state = [] { return std::string("running"); };
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  std::uint64_t next_client_id = 1;
  SenderThreads* senders = nullptr;        //!< null: WebSocket sessions run on the io_context thread
  std::atomic<std::size_t> live_sessions{0};  //!< WebSocket session objects alive (shutdown waits)
  //! Frames dropped from slow clients' queues; copied to metrics.counters.client_drops by
  //! sync_counters() (the sender threads count them).
  std::atomic<std::uint64_t> client_drops{0};
  std::size_t http_sessions = 0;           //!< HTTP connections not (yet) upgraded
  std::map<asio::ip::address, std::size_t> http_per_address;  //!< of those, per client address
  std::atomic<bool> stopping{false};       //!< set at shutdown: new upgrades are refused

  //! io_context thread: brings the counters the sender threads keep into metrics.counters.
  void sync_counters() noexcept { metrics.counters.client_drops = client_drops.load(std::memory_order_relaxed); }
};

}  // namespace legik::server
