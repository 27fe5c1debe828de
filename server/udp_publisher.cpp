#include "server/udp_publisher.hpp"

#include <algorithm>
#include <charconv>
#include <stdexcept>
#include <system_error>

#include <boost/asio/ip/multicast.hpp>
#include <fmt/format.h>

namespace legik::server {

udp::endpoint parse_udp_destination(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw std::invalid_argument(fmt::format("UDP destination '{}' must be HOST:PORT", text));
  }
  std::string host = text.substr(0, colon);
  if (host == "localhost") host = "127.0.0.1";
  unsigned port = 0;
  const char* first = text.data() + colon + 1;
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, port);
  if (ec != std::errc{} || ptr != last || port == 0 || port > 65535) {
    throw std::invalid_argument(fmt::format("UDP destination '{}': port must be 1..65535", text));
  }
  boost::system::error_code bad;
  const auto address = asio::ip::make_address_v4(host, bad);
  if (bad) {
    throw std::invalid_argument(fmt::format("UDP destination '{}': '{}' is not an IPv4 address", text, host));
  }
  return {address, static_cast<unsigned short>(port)};
}

UdpPublisher::UdpPublisher(asio::io_context& io, const StreamInfo& info, Metrics& metrics,
                           std::vector<udp::endpoint> destinations, const UdpMulticastConfig& multicast)
    : info_(info), metrics_(metrics), socket_(io, udp::v4()),
      destinations_(std::move(destinations)), all_(default_subscription(info)) {
  socket_.non_blocking(true);
  socket_.set_option(asio::ip::multicast::hops(static_cast<int>(multicast.ttl)));
  socket_.set_option(asio::ip::multicast::enable_loopback(multicast.loop));
  // An unbound socket would be bound to 0.0.0.0 (every interface) by its first send.
  if (std::all_of(destinations_.begin(), destinations_.end(),
                  [](const udp::endpoint& to) { return to.address().is_loopback(); })) {
    socket_.bind({asio::ip::address_v4::loopback(), 0});
  } else if (!multicast.interface.empty()) {
    boost::system::error_code ec;
    const auto itf = asio::ip::make_address_v4(multicast.interface, ec);
    if (!ec) socket_.set_option(asio::ip::multicast::outbound_interface(itf), ec);
    if (!ec) socket_.bind({itf, 0}, ec);
    if (ec) {
      throw std::system_error(ec, fmt::format("/outputs/udp_multicast/interface {}: cannot send from it",
                                              multicast.interface));
    }
  }
}

void UdpPublisher::send(std::string_view text) {
  for (const udp::endpoint& to : destinations_) {
    boost::system::error_code ec;
    socket_.send_to(asio::buffer(text.data(), text.size()), to, 0, ec);
    if (ec) {
      ++metrics_.counters.udp_errors;
    } else {
      ++metrics_.counters.udp_datagrams;
    }
  }
}

void UdpPublisher::warm(const FrameRecord& frame) noexcept {
  if (destinations_.empty()) return;
  try {
    (void)writer_.write(frame, info_, all_);
  } catch (...) {  // as in WsPublisher::warm
  }
}

void UdpPublisher::publish(const FrameRecord& frame) {
  if (destinations_.empty()) return;
  const std::string_view whole = writer_.write(frame, info_, all_);
  if (whole.size() <= kMaxDatagram || frame.chains.size() <= 1) {
    send(whole);
    return;
  }
  Subscription one = all_;
  for (std::size_t c = 0; c < frame.chains.size() && c < 32; ++c) {
    one.chain_mask = 1u << c;
    send(writer_.write(frame, info_, one));
  }
}

}  // namespace legik::server
