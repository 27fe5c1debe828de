#pragma once

// NatNet client for legikd: command-socket handshake (CONNECT → SERVERINFO gives the stream
// version), model definitions at start / when a frame says models changed / when a frame carries
// a marker set they do not describe (at most once a second: Motive sends them only on request) /
// after a server restart, unicast keep-alives or a multicast join on a chosen interface, frames accepted on
// both sockets, frame-gap counting, reconnection when the server goes away and comes back.
// One io_context thread; fixed receive buffers; frames parse into one reused Frame.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/steady_timer.hpp>

#include "protocol/natnet_parser.hpp"
#include "protocol/natnet_types.hpp"

namespace legik::server {

struct NatNetClientOptions {
  std::string server_address = "127.0.0.1";
  std::uint16_t command_port = natnet::kDefaultCommandPort;
  std::string local_address = "127.0.0.1";  //!< command socket bind + multicast interface
  bool multicast = false;                   //!< false: unicast (frames come to the command socket)
  std::string multicast_group = "239.255.42.99";
  std::uint16_t data_port = natnet::kDefaultDataPort;  //!< multicast data port
  std::chrono::milliseconds keepalive_interval{500};   //!< unicast keep-alive / retry tick
  std::chrono::milliseconds server_timeout{2000};      //!< silence after which the server is gone
  //! Silence after which the next packet starts a new handshake (the server may have restarted
  //! with another version): frames are dropped until its SERVERINFO arrives.
  std::chrono::milliseconds resync_gap{300};
  natnet::ParseMode mode = natnet::ParseMode::Lenient;
};

//! Counters since start(); read them from the io_context thread.
struct NatNetClientStats {
  std::uint64_t frames = 0;            //!< frames delivered to the handler
  std::uint64_t frame_gaps = 0;        //!< frame numbers skipped between delivered frames
  std::uint64_t frames_dropped = 0;    //!< frames before the version was known, or unparseable
  std::uint64_t parse_errors = 0;      //!< packets with a hard parse error
  std::uint64_t parse_warnings = 0;    //!< frames with a tolerated deviation (lenient mode)
  std::uint64_t connects_sent = 0;
  std::uint64_t server_infos = 0;
  std::uint64_t model_requests = 0;
  std::uint64_t model_defs = 0;
  //! Frames that asked for model definitions again because they carried a marker set the
  //! current ones do not describe (a new asset whose "models changed" frame was missed).
  std::uint64_t undescribed_sets = 0;
  std::uint64_t server_lost = 0;       //!< server_timeout expired while connected
  std::uint64_t server_restarts = 0;   //!< frame numbers went backwards or server came back
  std::uint64_t socket_errors = 0;
  std::uint64_t foreign_packets = 0;   //!< datagrams from another address than the server's
  //! Non-frame messages (SERVERINFO, MODELDEF, ...) from the server's host but not from its
  //! command port, or arriving on the data socket: never replies to our requests, ignored.
  std::uint64_t spoofed_packets = 0;
  std::uint64_t resyncs = 0;           //!< handshakes started again (silence, restart, parse error)
};

class NatNetClient {
 public:
  //! Called for every parsed frame, on the io_context thread; the Frame is reused afterwards.
  using FrameHandler = std::function<void(const natnet::Frame&)>;

  //! Opens and binds the sockets (throws std::runtime_error naming the address on failure).
  NatNetClient(boost::asio::io_context& io, NatNetClientOptions options, FrameHandler on_frame);

  void start();
  void stop();

  [[nodiscard]] bool connected() const noexcept { return connected_; }
  [[nodiscard]] natnet::NatNetVersion version() const noexcept { return version_; }
  [[nodiscard]] const natnet::ServerInfo& server_info() const noexcept { return server_info_; }
  [[nodiscard]] const natnet::ModelDef& model() const noexcept { return model_; }
  [[nodiscard]] bool has_model() const noexcept { return stats_.model_defs > 0; }
  //! True from a (re)handshake until its model definitions arrived: frames may not match the
  //! last model.
  [[nodiscard]] bool awaiting_model() const noexcept { return awaiting_model_; }
  //! Frames and packets that could not be used because they are malformed, foreign or spoofed.
  [[nodiscard]] std::uint64_t bad_packets() const noexcept {
    return stats_.parse_errors + stats_.foreign_packets + stats_.spoofed_packets;
  }
  [[nodiscard]] const NatNetClientStats& stats() const noexcept { return stats_; }
  //! Datagrams the kernel dropped on legikd's two NatNet sockets because their receive buffers
  //! were full (Linux SO_MEMINFO; 0 where the platform does not report it). These never reached
  //! legikd, so they are neither frames nor counted in bad_packets().
  [[nodiscard]] std::uint64_t kernel_drops() const noexcept;
  [[nodiscard]] std::uint16_t command_local_port() const;
  [[nodiscard]] std::uint16_t data_local_port() const;

 private:
  using udp = boost::asio::ip::udp;
  using Buffer = std::array<std::byte, 65536>;

  void receive(udp::socket& socket, Buffer& buffer, udp::endpoint& from);
  void on_packet(std::span<const std::byte> packet, bool reply_port);
  void on_frame(std::span<const std::byte> packet);
  void on_server_info(const natnet::ServerInfo& info);
  void on_tick();
  void send(const natnet::Message& message);
  void request_model();
  [[nodiscard]] bool describes_every_set(const natnet::Frame& frame) const noexcept;
  void resync();

  NatNetClientOptions options_;
  FrameHandler on_frame_;
  udp::endpoint server_;
  udp::socket command_socket_;
  udp::socket data_socket_;
  boost::asio::steady_timer timer_;
  Buffer command_buffer_{};
  Buffer data_buffer_{};
  udp::endpoint command_from_;
  udp::endpoint data_from_;
  std::vector<std::byte> out_;
  natnet::Frame frame_;
  natnet::Message message_;
  natnet::ServerInfo server_info_;
  natnet::ModelDef model_;
  natnet::NatNetVersion version_{3, 0};
  bool version_known_ = false;
  bool connected_ = false;
  bool stopped_ = false;
  bool model_pending_ = false;
  bool awaiting_model_ = false;
  std::optional<std::int32_t> last_frame_number_;
  std::chrono::steady_clock::time_point last_heard_{};
  std::chrono::steady_clock::time_point model_requested_at_{};
  std::chrono::steady_clock::time_point undescribed_request_at_{};  //!< see stats_.undescribed_sets
  std::chrono::steady_clock::time_point resync_at_{};
  NatNetClientStats stats_;
};

}  // namespace legik::server
