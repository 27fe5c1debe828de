#include "server/natnet_client.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include <boost/asio/ip/multicast.hpp>

#if defined(__linux__)
#include <linux/sock_diag.h>
#include <sys/socket.h>
#endif

#include "protocol/natnet_encoder.hpp"

namespace legik::server {
namespace {

namespace asio = boost::asio;
namespace nn = natnet;
using udp = asio::ip::udp;
using Clock = std::chrono::steady_clock;

constexpr std::int32_t kLateFrameWindow = 10;  // this far behind: a late datagram, not a restart
constexpr auto kModelRetry = std::chrono::seconds(1);

// NatNetLib 3.0's connect: an sSender naming the client and its NatNet version.
nn::Connect connect_message() {
  nn::Connect connect;
  connect.sender = nn::Sender{"legikd", {0, 1, 0, 0}, {3, 0, 0, 0}};
  return connect;
}

asio::ip::address address_option(const std::string& text, const char* what) {
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(text, ec);
  if (ec || !address.is_v4()) {
    throw std::runtime_error(std::string(what) + " '" + text + "' is not an IPv4 address");
  }
  return address;
}

void open_and_bind(udp::socket& socket, const udp::endpoint& at, bool reuse, const char* what) {
  boost::system::error_code ec;
  socket.open(udp::v4(), ec);
  if (!ec && reuse) socket.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) socket.bind(at, ec);
  if (ec) {
    throw std::runtime_error(std::string("cannot bind the NatNet ") + what + " socket to " +
                             at.address().to_string() + ":" + std::to_string(at.port()) + ": " +
                             ec.message());
  }
  // Big frames arrive in bursts; ask for a large kernel buffer (best effort).
  socket.set_option(asio::socket_base::receive_buffer_size(1 << 20), ec);
}

// The kernel's count of datagrams dropped on this socket (receive buffer full).
std::uint64_t socket_drops(udp::socket& socket) noexcept {
#if defined(__linux__) && defined(SO_MEMINFO)
  if (!socket.is_open()) return 0;
  std::uint32_t info[SK_MEMINFO_VARS] = {};
  socklen_t size = sizeof info;
  if (::getsockopt(socket.native_handle(), SOL_SOCKET, SO_MEMINFO, info, &size) != 0 ||
      size <= SK_MEMINFO_DROPS * sizeof(std::uint32_t)) {
    return 0;
  }
  return info[SK_MEMINFO_DROPS];
#else
  (void)socket;
  return 0;
#endif
}

}  // namespace

std::uint64_t NatNetClient::kernel_drops() const noexcept {
  // getsockopt does not modify the socket; native_handle() is not const in Asio.
  auto& self = const_cast<NatNetClient&>(*this);
  return socket_drops(self.command_socket_) + socket_drops(self.data_socket_);
}

NatNetClient::NatNetClient(asio::io_context& io, NatNetClientOptions options,
                           FrameHandler on_frame)
    : options_(std::move(options)),
      on_frame_(std::move(on_frame)),
      server_(address_option(options_.server_address, "server address"), options_.command_port),
      command_socket_(io),
      data_socket_(io),
      timer_(io) {
  const auto local = address_option(options_.local_address, "local address");
  open_and_bind(command_socket_, {local, 0}, false, "command");
  if (options_.multicast) {
    const auto group = address_option(options_.multicast_group, "multicast group");
    if (!group.is_multicast()) {
      throw std::runtime_error("multicast group '" + options_.multicast_group +
                               "' is not a multicast address");
    }
    // Bound to the group (a socket bound to 127.0.0.1 would not see group traffic).
    open_and_bind(data_socket_, {group, options_.data_port}, true, "data");
    boost::system::error_code ec;
    data_socket_.set_option(asio::ip::multicast::join_group(group.to_v4(), local.to_v4()), ec);
    if (ec) {
      throw std::runtime_error("cannot join " + options_.multicast_group + " on " +
                               options_.local_address + ": " + ec.message());
    }
  } else {
    open_and_bind(data_socket_, {local, 0}, false, "data");
  }
}

std::uint16_t NatNetClient::command_local_port() const {
  return command_socket_.local_endpoint().port();
}

std::uint16_t NatNetClient::data_local_port() const { return data_socket_.local_endpoint().port(); }

void NatNetClient::start() {
  stopped_ = false;
  receive(command_socket_, command_buffer_, command_from_);
  receive(data_socket_, data_buffer_, data_from_);
  on_tick();
}

void NatNetClient::stop() {
  if (stopped_) return;
  stopped_ = true;
  if (connected_) send(nn::Disconnect{});
  connected_ = false;
  timer_.cancel();
  boost::system::error_code ignored;
  command_socket_.close(ignored);
  data_socket_.close(ignored);
}

void NatNetClient::receive(udp::socket& socket, Buffer& buffer, udp::endpoint& from) {
  socket.async_receive_from(
      asio::buffer(buffer), from,
      [this, &socket, &buffer, &from](const boost::system::error_code& ec, std::size_t bytes) {
        if (stopped_ || ec == asio::error::operation_aborted) return;
        if (ec) {
          ++stats_.socket_errors;
        } else if (from.address() == server_.address()) {
          const auto now = Clock::now();
          if (connected_ && now - last_heard_ > options_.resync_gap) resync();
          last_heard_ = now;
          // Only the server's command port answers our requests (SERVERINFO, MODELDEF); frames
          // may come from any port of the server's host (Motive sends them from its data port).
          const bool reply_port = &socket == &command_socket_ && from.port() == server_.port();
          on_packet(std::span<const std::byte>(buffer.data(), bytes), reply_port);
        } else {
          ++stats_.foreign_packets;
        }
        receive(socket, buffer, from);
      });
}

void NatNetClient::on_packet(std::span<const std::byte> packet, bool reply_port) {
  nn::PacketHeader header;
  if (nn::parse_header(packet, header)) {
    ++stats_.parse_errors;
    return;
  }
  if (header.id == static_cast<std::uint16_t>(nn::MessageId::FrameOfData)) {
    on_frame(packet);
    return;
  }
  if (!reply_port) {
    // A forged SERVERINFO would switch the stream's version, a forged MODELDEF its labels.
    ++stats_.spoofed_packets;
    return;
  }
  const nn::ParseResult r = nn::parse_message(packet, version_, message_, options_.mode);
  if (r.error) {
    ++stats_.parse_errors;
    return;
  }
  if (const auto* info = std::get_if<nn::ServerInfo>(&message_)) {
    on_server_info(*info);
  } else if (auto* model = std::get_if<nn::ModelDef>(&message_)) {
    if (!version_known_) return;
    model_ = std::move(*model);
    model_pending_ = false;
    awaiting_model_ = false;
    ++stats_.model_defs;
  }
  // Responses, message strings and echo replies need no action here.
}

void NatNetClient::on_server_info(const nn::ServerInfo& info) {
  ++stats_.server_infos;
  if (!connected_ && stats_.server_infos > 1) ++stats_.server_restarts;  // it came back
  server_info_ = info;
  const nn::NatNetVersion v{info.sender.natnet_version[0], info.sender.natnet_version[1]};
  version_known_ = nn::is_supported(v);
  version_ = v;
  connected_ = true;
  last_frame_number_.reset();
  model_pending_ = false;
  if (version_known_) {
    awaiting_model_ = true;
    request_model();
  }
}

void NatNetClient::on_frame(std::span<const std::byte> packet) {
  if (!version_known_) {
    ++stats_.frames_dropped;
    return;
  }
  const nn::ParseResult r = nn::parse_frame(packet, version_, frame_, options_.mode);
  if (r.error) {
    ++stats_.parse_errors;
    ++stats_.frames_dropped;
    // Perhaps the server now streams another version: ask again (at most once a second),
    // meanwhile keep parsing with the version we have.
    if (Clock::now() - resync_at_ > kModelRetry) {
      resync_at_ = Clock::now();
      ++stats_.resyncs;
      send(connect_message());
    }
    return;
  }
  if (r.warning) ++stats_.parse_warnings;
  const std::int32_t n = frame_.frame_number;
  if (last_frame_number_) {
    const std::int64_t last = *last_frame_number_;
    if (n == last || (n < last && last - n <= kLateFrameWindow)) {
      ++stats_.frames_dropped;  // duplicate (both sockets) or late
      return;
    }
    if (n > last) {
      stats_.frame_gaps += static_cast<std::uint64_t>(n - last - 1);
    } else {
      // Numbering started again: a restarted server, whose version and models may differ.
      ++stats_.server_restarts;
      ++stats_.frames_dropped;
      resync();
      return;
    }
  }
  last_frame_number_ = n;
  if ((frame_.params & nn::kFrameModelsChanged) != 0) {
    request_model();
  } else if (!model_pending_ && !describes_every_set(frame_) &&
             Clock::now() - undescribed_request_at_ >= kModelRetry) {
    undescribed_request_at_ = Clock::now();
    ++stats_.undescribed_sets;
    request_model();
  }
  ++stats_.frames;
  if (on_frame_) on_frame_(frame_);
}

bool NatNetClient::describes_every_set(const nn::Frame& frame) const noexcept {
  for (const auto& set : frame.marker_sets) {
    const bool described = std::any_of(model_.descriptions.begin(), model_.descriptions.end(), [&](const auto& d) {
      const auto* desc = std::get_if<nn::MarkerSetDesc>(&d);
      return desc != nullptr && desc->name == set.name;
    });
    if (!described) return false;
  }
  return true;
}

void NatNetClient::request_model() {
  const auto now = Clock::now();
  if (model_pending_ && now - model_requested_at_ < kModelRetry) return;
  model_pending_ = true;
  model_requested_at_ = now;
  ++stats_.model_requests;
  send(nn::RequestModelDef{});
}

// Forgets the version and handshakes again now; frames are dropped until SERVERINFO.
void NatNetClient::resync() {
  ++stats_.resyncs;
  connected_ = false;
  version_known_ = false;
  last_frame_number_.reset();
  resync_at_ = Clock::now();
  ++stats_.connects_sent;
  send(connect_message());
}

void NatNetClient::on_tick() {
  if (stopped_) return;
  const auto now = Clock::now();
  if (connected_ && now - last_heard_ > options_.server_timeout) {
    connected_ = false;
    ++stats_.server_lost;
  }
  if (!connected_) {
    // NatNetLib 3.0's connect: an sSender naming the client and its NatNet version.
    ++stats_.connects_sent;
    send(connect_message());
  } else if (!options_.multicast) {
    send(nn::KeepAlive{});
  }
  if (model_pending_ && now - model_requested_at_ >= kModelRetry) request_model();
  timer_.expires_after(options_.keepalive_interval);
  timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) on_tick();
  });
}

void NatNetClient::send(const nn::Message& message) {
  if (nn::encode_message(message, version_, out_)) return;  // only empty/fixed messages here
  boost::system::error_code ec;
  command_socket_.send_to(asio::buffer(out_), server_, 0, ec);
  if (ec) ++stats_.socket_errors;
}

}  // namespace legik::server
