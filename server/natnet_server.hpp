#pragma once

// The one NatNet server (Motive's side of the protocol) that both `legik natnet-sim` and legikd's
// NatNet output (`outputs.natnet`) run: the command socket (CONNECT, DISCOVERY -> SERVERINFO,
// REQUEST_MODELDEF -> MODELDEF, REQUEST -> RESPONSE, ECHOREQUEST -> ECHORESPONSE, KEEPALIVE,
// DISCONNECT), the client list and the data socket frames go out of: unicast to the address each
// client's CONNECT came from (as Motive serves NaturalPoint's sample clients), or to a multicast
// group. What is served (model, frames, the meaning of text commands) is the owner's, through
// the callbacks. io_context thread only.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>

#include "protocol/natnet_types.hpp"
#include "protocol/natnet_version.hpp"
#include "server/metrics.hpp"

namespace legik::server {

struct NatNetServerOptions {
  std::string local_address = "127.0.0.1";  //!< IPv4; loopback unless allow_remote
  bool allow_remote = false;                 //!< a non-loopback local address was asked for explicitly
  std::uint16_t command_port = natnet::kDefaultCommandPort;  //!< 0 = any free port
  std::uint16_t data_port = natnet::kDefaultDataPort;        //!< 0 = any free port
  std::string multicast_group;               //!< empty = unicast
  natnet::NatNetVersion version{3, 1};       //!< the stream version SERVERINFO announces
  natnet::Sender app{"legikd", {0, 1, 0, 0}, {}};  //!< name and app version (natnet_version is set from `version`)
  //! A client that sends nothing for this long is dropped; zero = never.
  std::chrono::milliseconds client_timeout{0};
  std::size_t max_clients = 64;              //!< the oldest client is dropped beyond this
};

//! The SERVERINFO a server with these options announces (pure; what the golden tests check).
[[nodiscard]] natnet::ServerInfo natnet_server_info(const NatNetServerOptions& options,
                                                    std::uint16_t data_port, bool multicast,
                                                    std::array<std::uint8_t, 4> group,
                                                    std::uint64_t clock_hz);

class NatNetServer {
 public:
  using udp = boost::asio::ip::udp;
  //! A text command's answer; nullopt = RESPONSE int32 0 (what Motive clients wait for).
  using RequestHandler = std::function<std::optional<natnet::Message>(const std::string& command)>;
  //! Writes the whole NAT_MODELDEF datagram to send now.
  using ModelDefWriter = std::function<void(std::vector<std::byte>& datagram)>;
  //! Writes the whole NAT_FRAMEOFDATA datagram for a REQUEST_FRAMEOFDATA poll; empty = no reply.
  using FrameWriter = std::function<void(std::vector<std::byte>& datagram)>;

  static constexpr std::uint64_t kTicksPerSecond = 1'000'000'000;  //!< hi-res clock: nanoseconds

  //! Binds both sockets (throws std::runtime_error naming the address and port on failure, or
  //! when the address is not loopback without allow_remote). `stats` outlives the server.
  NatNetServer(boost::asio::io_context& io, const NatNetServerOptions& options, NatNetServerStats& stats);

  void on_request(RequestHandler handler) { on_request_ = std::move(handler); }
  void on_model_def(ModelDefWriter writer) { model_def_ = std::move(writer); }
  void on_frame_request(FrameWriter writer) { frame_request_ = std::move(writer); }

  void start();
  void stop();

  //! Sends one datagram to every live client (or the group); clients past their timeout are
  //! dropped first. Never blocks.
  void send_frame(std::span<const std::byte> datagram);

  [[nodiscard]] std::uint16_t command_port() const;
  //! The port frames go to in multicast mode, else the data socket's own (source) port.
  [[nodiscard]] std::uint16_t data_port() const;
  [[nodiscard]] bool multicast() const noexcept { return multicast_; }
  [[nodiscard]] natnet::NatNetVersion version() const noexcept { return options_.version; }
  void set_version(natnet::NatNetVersion v) noexcept { options_.version = v; }
  [[nodiscard]] std::size_t client_count() const noexcept { return clients_.size(); }
  [[nodiscard]] natnet::ServerInfo server_info() const;
  //! Hi-res ticks (kTicksPerSecond) since start().
  [[nodiscard]] std::uint64_t ticks() const;

 private:
  struct Client {
    udp::endpoint endpoint;
    std::chrono::steady_clock::time_point last_seen;
  };

  void receive_command();
  void on_command(std::size_t bytes);
  void handle(const natnet::Message& message, const udp::endpoint& from);
  void reply(const natnet::Message& message, const udp::endpoint& to);
  void send_command(std::span<const std::byte> datagram, const udp::endpoint& to);
  bool send(udp::socket& socket, std::span<const std::byte> datagram, const udp::endpoint& to);
  void add_client(const udp::endpoint& client);
  void touch(const udp::endpoint& client);
  void remove_client(const udp::endpoint& client);
  void expire_clients();
  void update_gauge() noexcept { stats_.clients = clients_.size(); }

  NatNetServerOptions options_;
  NatNetServerStats& stats_;
  udp::socket command_socket_;
  udp::socket data_socket_;
  udp::endpoint multicast_target_;
  bool multicast_ = false;
  bool stopped_ = false;
  RequestHandler on_request_;
  ModelDefWriter model_def_;
  FrameWriter frame_request_;
  std::chrono::steady_clock::time_point start_time_ = std::chrono::steady_clock::now();
  std::array<std::byte, 65536> receive_buffer_{};
  udp::endpoint sender_;
  std::vector<Client> clients_;
  std::vector<std::byte> out_;
};

}  // namespace legik::server
