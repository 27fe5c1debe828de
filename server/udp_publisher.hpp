#pragma once

// UDP JSON output: one compact `frame` datagram per frame per destination; a frame over
// kMaxDatagram bytes goes out as one datagram per chain with the same seq.

#include <cstddef>
#include <string>
#include <vector>

#include "server/metrics.hpp"
#include "server/net.hpp"
#include "server/result_json.hpp"
#include "server/server_config.hpp"
#include "server/source_frame.hpp"

namespace legik::server {

inline constexpr std::size_t kMaxDatagram = 1400;

//! "HOST:PORT" (IPv4 literal or "localhost") -> endpoint; throws std::invalid_argument naming it.
[[nodiscard]] udp::endpoint parse_udp_destination(const std::string& text);

class UdpPublisher final : public FramePublisher {
 public:
  //! Opens a non-blocking IPv4 socket, bound to 127.0.0.1 when every destination is on loopback,
  //! else to the multicast interface when one is given (else the system binds it at the first
  //! send). Multicast destinations leave through `multicast` (interface, TTL, loop). Sends never
  //! block the io thread; a failed send is counted, not retried. Throws std::system_error naming
  //! the interface when it cannot be used.
  UdpPublisher(asio::io_context& io, const StreamInfo& info, Metrics& metrics,
               std::vector<udp::endpoint> destinations, const UdpMulticastConfig& multicast = {});
  void publish(const FrameRecord& frame) override;
  //! Serialises `frame` (the whole frame) into the writer's buffer.
  void warm(const FrameRecord& frame) noexcept override;
  //! Where datagrams are sent from.
  [[nodiscard]] udp::endpoint local_endpoint() const { return socket_.local_endpoint(); }

 private:
  void send(std::string_view text);

  const StreamInfo& info_;
  Metrics& metrics_;
  udp::socket socket_;
  std::vector<udp::endpoint> destinations_;
  FrameWriter writer_;
  Subscription all_;
};

}  // namespace legik::server
