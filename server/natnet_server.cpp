#include "server/natnet_server.hpp"

#include <algorithm>
#include <stdexcept>

#include <boost/asio/ip/multicast.hpp>

#include "protocol/natnet_encoder.hpp"
#include "protocol/natnet_parser.hpp"

namespace legik::server {
namespace {

namespace asio = boost::asio;
namespace nn = natnet;
using udp = asio::ip::udp;

asio::ip::address local_address(const NatNetServerOptions& o) {
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(o.local_address, ec);
  if (ec || !address.is_v4()) {
    throw std::runtime_error("NatNet server: local address " + o.local_address + " is not an IPv4 address");
  }
  if (!address.is_loopback() && !o.allow_remote) {
    throw std::runtime_error("NatNet server: local address " + o.local_address +
                             " is not loopback (127.x.x.x); serving other hosts must be allowed explicitly");
  }
  return address;
}

udp::socket bind_socket(asio::io_context& io, const asio::ip::address& address, std::uint16_t port,
                        const char* what) {
  udp::socket socket(io);
  boost::system::error_code ec;
  socket.open(udp::v4(), ec);
  if (!ec) socket.bind({address, port}, ec);
  if (ec) {
    throw std::runtime_error(std::string("cannot bind the NatNet ") + what + " socket to " +
                             address.to_string() + ":" + std::to_string(port) + ": " + ec.message());
  }
  socket.non_blocking(true);
  return socket;
}

}  // namespace

nn::ServerInfo natnet_server_info(const NatNetServerOptions& options, std::uint16_t data_port,
                                  bool multicast, std::array<std::uint8_t, 4> group,
                                  std::uint64_t clock_hz) {
  nn::ServerInfo info;
  info.sender = options.app;
  info.sender.natnet_version = {options.version.major, options.version.minor, 0, 0};
  info.has_connection_info = nn::has(options.version, nn::Feature::ServerInfoConnection);
  info.high_res_clock_frequency = clock_hz;
  info.data_port = data_port;
  info.is_multicast = multicast;
  if (multicast) info.multicast_address = group;
  return info;
}

NatNetServer::NatNetServer(asio::io_context& io, const NatNetServerOptions& options,
                           NatNetServerStats& stats)
    : options_(options),
      stats_(stats),
      command_socket_(bind_socket(io, local_address(options), options.command_port, "command")),
      data_socket_(bind_socket(io, local_address(options), options.data_port, "data")) {
  if (!options_.multicast_group.empty()) {
    boost::system::error_code ec;
    const auto group = asio::ip::make_address(options_.multicast_group, ec);
    if (ec || !group.is_multicast() || !group.is_v4()) {
      throw std::runtime_error("NatNet server: " + options_.multicast_group + " is not an IPv4 multicast group");
    }
    multicast_ = true;
    multicast_target_ = {group, options_.data_port == 0 ? nn::kDefaultDataPort : options_.data_port};
    // Group traffic leaves by the local interface; on loopback it stays on this host.
    data_socket_.set_option(asio::ip::multicast::outbound_interface(local_address(options_).to_v4()));
    data_socket_.set_option(asio::ip::multicast::enable_loopback(true));
    data_socket_.set_option(asio::ip::multicast::hops(1));
  }
}

std::uint16_t NatNetServer::command_port() const { return command_socket_.local_endpoint().port(); }

std::uint16_t NatNetServer::data_port() const {
  return multicast_ ? multicast_target_.port() : data_socket_.local_endpoint().port();
}

std::uint64_t NatNetServer::ticks() const {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start_time_)
          .count());
}

nn::ServerInfo NatNetServer::server_info() const {
  const auto group = multicast_ ? multicast_target_.address().to_v4().to_bytes()
                                : std::array<std::uint8_t, 4>{};
  return natnet_server_info(options_, data_port(), multicast_, group, kTicksPerSecond);
}

void NatNetServer::start() {
  start_time_ = std::chrono::steady_clock::now();
  receive_command();
}

void NatNetServer::stop() {
  stopped_ = true;
  boost::system::error_code ignored;
  command_socket_.close(ignored);
  data_socket_.close(ignored);
}

void NatNetServer::receive_command() {
  command_socket_.async_receive_from(
      asio::buffer(receive_buffer_), sender_, [this](const boost::system::error_code& ec, std::size_t bytes) {
        if (ec == asio::error::operation_aborted || stopped_) return;
        if (!ec) on_command(bytes);
        receive_command();
      });
}

// Garbage and truncated datagrams are counted and get no answer (a reply to a forged source
// address would make the server a reflector).
void NatNetServer::on_command(std::size_t bytes) {
  nn::Message message;
  const auto packet = std::span<const std::byte>(receive_buffer_.data(), bytes);
  const nn::ParseResult r = nn::parse_message(packet, options_.version, message, nn::ParseMode::Lenient);
  if (r.error) {
    ++stats_.bad_requests;
    return;
  }
  ++stats_.requests;
  handle(message, sender_);
}

void NatNetServer::handle(const nn::Message& message, const udp::endpoint& from) {
  touch(from);
  switch (nn::message_id(message)) {
    case nn::MessageId::Connect:
      add_client(from);
      reply(server_info(), from);
      break;
    case nn::MessageId::Discovery: reply(server_info(), from); break;
    case nn::MessageId::KeepAlive: add_client(from); break;
    case nn::MessageId::Disconnect: remove_client(from); break;
    case nn::MessageId::RequestModelDef:
      if (model_def_) {
        model_def_(out_);
        send_command(out_, from);
      }
      break;
    case nn::MessageId::RequestFrameOfData:
      if (frame_request_) {
        frame_request_(out_);
        if (!out_.empty()) send_command(out_, from);
      }
      break;
    case nn::MessageId::EchoRequest:
      reply(nn::EchoResponse{std::get<nn::EchoRequest>(message).client_timestamp, ticks()}, from);
      break;
    case nn::MessageId::Request: {
      std::optional<nn::Message> answer;
      if (on_request_) answer = on_request_(std::get<nn::Request>(message).command);
      reply(answer ? *answer : nn::Message{nn::Response::from_int32(0)}, from);
      break;
    }
    default: ++stats_.bad_requests; break;  // server-to-client messages: not a request
  }
}

void NatNetServer::reply(const nn::Message& message, const udp::endpoint& to) {
  if (nn::encode_message(message, options_.version, out_)) {
    ++stats_.send_errors;
    return;
  }
  send_command(out_, to);
}

// Non-blocking: a full socket buffer or a refusing client costs that datagram only (counted).
bool NatNetServer::send(udp::socket& socket, std::span<const std::byte> datagram, const udp::endpoint& to) {
  boost::system::error_code ec;
  socket.send_to(asio::buffer(datagram.data(), datagram.size()), to, 0, ec);
  ++(ec ? stats_.send_errors : stats_.packets);
  return !ec;
}

void NatNetServer::send_command(std::span<const std::byte> datagram, const udp::endpoint& to) {
  send(command_socket_, datagram, to);
}

void NatNetServer::send_frame(std::span<const std::byte> datagram) {
  if (stopped_) return;
  expire_clients();
  const auto send_to = [&](const udp::endpoint& to) {
    if (send(data_socket_, datagram, to)) ++stats_.frames;
  };
  if (multicast_) {
    send_to(multicast_target_);
  } else {
    for (const Client& c : clients_) send_to(c.endpoint);
  }
}

void NatNetServer::add_client(const udp::endpoint& client) {
  const auto it = std::find_if(clients_.begin(), clients_.end(),
                               [&](const Client& c) { return c.endpoint == client; });
  if (it != clients_.end()) return;
  if (clients_.size() >= options_.max_clients) clients_.erase(clients_.begin());
  clients_.push_back({client, std::chrono::steady_clock::now()});
  update_gauge();
}

void NatNetServer::touch(const udp::endpoint& client) {
  for (Client& c : clients_) {
    if (c.endpoint == client) c.last_seen = std::chrono::steady_clock::now();
  }
}

void NatNetServer::remove_client(const udp::endpoint& client) {
  std::erase_if(clients_, [&](const Client& c) { return c.endpoint == client; });
  update_gauge();
}

void NatNetServer::expire_clients() {
  if (options_.client_timeout.count() <= 0) return;
  const auto oldest = std::chrono::steady_clock::now() - options_.client_timeout;
  const std::size_t dropped =
      std::erase_if(clients_, [&](const Client& c) { return c.last_seen < oldest; });
  if (dropped == 0) return;
  stats_.clients_timed_out += dropped;
  update_gauge();
}

}  // namespace legik::server
