#pragma once

// Pure NatNet parsing over byte spans: one datagram (header + payload) in, a message out.
// Every count and length is checked against the bytes left before it is used.

#include <cstddef>
#include <cstdint>
#include <span>
#include <system_error>

#include "protocol/natnet_error.hpp"
#include "protocol/natnet_io.hpp"
#include "protocol/natnet_types.hpp"
#include "protocol/natnet_version.hpp"

namespace legik::natnet {

//! The outcome of parsing one datagram.
struct ParseResult {
  //! Hard error: the message is incomplete. The output keeps every element that parsed
  //! completely before it (blocks after it are empty), so lenient callers may still use it.
  std::error_code error;
  //! Lenient mode only: the first deviation that was tolerated (trailing bytes, eod != 0,
  //! a 4.1 byte count that disagrees, datagram longer than its header says). Strict mode turns
  //! these into `error`.
  std::error_code warning;
  std::size_t consumed = 0;  //!< payload bytes walked
  [[nodiscard]] bool ok() const noexcept { return !error; }
};

struct PacketHeader {
  std::uint16_t id = 0;             //!< iMessage (a MessageId value if known)
  std::uint16_t payload_bytes = 0;  //!< nDataBytes
};

//! Reads the 4-byte header; HeaderTooShort below 4 bytes.
[[nodiscard]] std::error_code parse_header(std::span<const std::byte> packet,
                                           PacketHeader& header) noexcept;

//! NAT_FRAMEOFDATA in stream version `version`, into an existing Frame whose vectors keep their
//! capacity (no allocation once the frame shape is stable).
ParseResult parse_frame(std::span<const std::byte> packet, NatNetVersion version, Frame& frame,
                        ParseMode mode = ParseMode::Strict);

//! NAT_MODELDEF in stream version `version`.
ParseResult parse_model_def(std::span<const std::byte> packet, NatNetVersion version,
                            ModelDef& model, ParseMode mode = ParseMode::Strict);

//! NAT_SERVERINFO: carries its own version; the 3.0+ fields are read when the payload has them.
ParseResult parse_server_info(std::span<const std::byte> packet, ServerInfo& info,
                              ParseMode mode = ParseMode::Strict);

//! Any message; `version` is used for FRAMEOFDATA and MODELDEF only.
ParseResult parse_message(std::span<const std::byte> packet, NatNetVersion version,
                          Message& message, ParseMode mode = ParseMode::Strict);

}  // namespace legik::natnet
