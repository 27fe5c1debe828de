#pragma once

// NatNet wire messages as plain structs (see shared/docs/natnet-protocol.md). Positions, sizes,
// mean errors and residuals are metres, as on the wire; quaternions are (x, y, z, w).

#include <array>
#include <compare>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "protocol/natnet_frame.hpp"
#include "protocol/natnet_model.hpp"

namespace legik::natnet {

//! The `iMessage` field of every datagram.
enum class MessageId : std::uint16_t {
  Connect = 0,
  ServerInfo = 1,
  Request = 2,
  Response = 3,
  RequestModelDef = 4,
  ModelDef = 5,
  RequestFrameOfData = 6,
  FrameOfData = 7,
  MessageString = 8,
  Disconnect = 9,
  KeepAlive = 10,
  DisconnectByTimeout = 11,
  EchoRequest = 12,
  EchoResponse = 13,
  Discovery = 14,
  UnrecognizedRequest = 100,
};

inline constexpr std::uint16_t kDefaultCommandPort = 1510;
inline constexpr std::uint16_t kDefaultDataPort = 1511;
inline constexpr std::array<std::uint8_t, 4> kDefaultMulticastGroup{239, 255, 42, 99};
inline constexpr std::size_t kHeaderBytes = 4;          //!< u16 iMessage + u16 nDataBytes
inline constexpr std::size_t kMaxPayloadBytes = 65535;  //!< nDataBytes is a u16
inline constexpr std::size_t kSenderBytes = 264;        //!< sSender: name[256] + 2 × u8[4]
inline constexpr std::size_t kSenderNameBytes = 256;

//! sSender: application name and versions (major, minor, build, revision).
struct Sender {
  std::string name;
  std::array<std::uint8_t, 4> app_version{};
  std::array<std::uint8_t, 4> natnet_version{};
  friend bool operator==(const Sender&, const Sender&) = default;
};

//! 4.x connect options that follow the sSender in NAT_CONNECT.
struct ConnectionOptions {
  std::uint8_t subscribed_data_only = 0;
  std::array<std::uint8_t, 4> bitstream_version{};  //!< all zero = "newest"
  friend bool operator==(const ConnectionOptions&, const ConnectionOptions&) = default;
};

//! NAT_CONNECT (0): any length is accepted; what is not understood is kept in `trailing`.
struct Connect {
  std::optional<Sender> sender;              //!< payload >= 264 bytes
  std::optional<ConnectionOptions> options;  //!< payload >= 269 bytes
  std::vector<std::byte> trailing;           //!< bytes after the understood part
  friend bool operator==(const Connect&, const Connect&) = default;
};

//! NAT_SERVERINFO (1): sSender, plus the connection info from NatNet 3.0 (279 bytes).
struct ServerInfo {
  Sender sender;
  bool has_connection_info = false;  //!< the 15 bytes after the sSender are present
  std::uint64_t high_res_clock_frequency = 0;  //!< ticks per second of the hi-res stamps
  std::uint16_t data_port = kDefaultDataPort;
  bool is_multicast = false;
  std::array<std::uint8_t, 4> multicast_address{};
  friend bool operator==(const ServerInfo&, const ServerInfo&) = default;
};

//! NAT_REQUEST (2): an ASCII command (may carry a binary tail, but no NUL inside).
struct Request {
  std::string command;
  friend bool operator==(const Request&, const Request&) = default;
};

//! NAT_RESPONSE (3): 4 bytes (int32 or f32, depends on the command) or a NUL-terminated string.
struct Response {
  std::vector<std::byte> payload;
  [[nodiscard]] std::optional<std::int32_t> as_int32() const noexcept;
  [[nodiscard]] std::optional<float> as_float() const noexcept;
  //! The text up to the first NUL; nullopt without a NUL.
  [[nodiscard]] std::optional<std::string> as_string() const;
  [[nodiscard]] static Response from_int32(std::int32_t v);
  [[nodiscard]] static Response from_float(float v);
  [[nodiscard]] static Response from_string(const std::string& s);
  friend bool operator==(const Response&, const Response&) = default;
};

//! Messages without payload.
struct RequestModelDef {
  friend bool operator==(const RequestModelDef&, const RequestModelDef&) = default;
};
struct RequestFrameOfData {
  friend bool operator==(const RequestFrameOfData&, const RequestFrameOfData&) = default;
};
struct Disconnect {
  friend bool operator==(const Disconnect&, const Disconnect&) = default;
};
struct KeepAlive {
  friend bool operator==(const KeepAlive&, const KeepAlive&) = default;
};
struct DisconnectByTimeout {
  friend bool operator==(const DisconnectByTimeout&, const DisconnectByTimeout&) = default;
};

//! NAT_MESSAGESTRING (8).
struct MessageString {
  std::string text;
  friend bool operator==(const MessageString&, const MessageString&) = default;
};

//! NAT_ECHOREQUEST (12): an opaque client stamp.
struct EchoRequest {
  std::uint64_t client_timestamp = 0;
  friend bool operator==(const EchoRequest&, const EchoRequest&) = default;
};

//! NAT_ECHORESPONSE (13): the echoed stamp and the server's receive time in hi-res ticks.
struct EchoResponse {
  std::uint64_t request_timestamp = 0;
  std::uint64_t server_receive_ticks = 0;
  friend bool operator==(const EchoResponse&, const EchoResponse&) = default;
};

//! NAT_DISCOVERY (14): the client's sSender.
struct Discovery {
  Sender sender;
  friend bool operator==(const Discovery&, const Discovery&) = default;
};

//! NAT_UNRECOGNIZED_REQUEST (100): payload kept as is (Motive sends an sSender-shaped one).
struct UnrecognizedRequest {
  std::vector<std::byte> payload;
  friend bool operator==(const UnrecognizedRequest&, const UnrecognizedRequest&) = default;
};

//! Any NatNet message. FRAMEOFDATA has its own allocation-free path (parse_frame).
using Message = std::variant<Connect, ServerInfo, Request, Response, RequestModelDef, ModelDef,
                             RequestFrameOfData, Frame, MessageString, Disconnect, KeepAlive,
                             DisconnectByTimeout, EchoRequest, EchoResponse, Discovery,
                             UnrecognizedRequest>;

//! The message id of a Message alternative.
[[nodiscard]] MessageId message_id(const Message& message) noexcept;
//! snake_case name of a message id ("frame_of_data", "server_info", ...); "unknown" otherwise.
[[nodiscard]] const char* message_name(std::uint16_t id) noexcept;

}  // namespace legik::natnet
