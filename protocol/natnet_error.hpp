#pragma once

#include <system_error>

namespace legik::natnet {

//! Why a NatNet packet could not be parsed or encoded.
enum class NatNetError {
  Truncated = 1,        //!< a field or element runs past the end of the payload
  HeaderTooShort,       //!< fewer than 4 bytes: no packet header
  LengthMismatch,       //!< datagram length != 4 + nDataBytes
  TrailingBytes,        //!< strict mode: payload bytes left after the message
  BadCount,             //!< a count is negative, over its cap or larger than the bytes left
  BadString,            //!< no NUL within the bytes left or the field's size limit
  BadEndOfData,         //!< strict mode: the end-of-data tag is not 0
  BlockSizeMismatch,    //!< strict mode: a 4.1+ byte count disagrees with the block's contents
  UnknownDescription,   //!< a MODELDEF dataset type we cannot skip (before 4.1)
  UnknownMessage,       //!< message id not in the protocol
  WrongMessage,         //!< the packet is not the message the caller asked for
  BadPayloadSize,       //!< fixed-size message with the wrong payload length
  UnsupportedVersion,   //!< stream version outside 2.0 … 4.x
  PayloadTooLarge,      //!< encoder: payload over 65 535 bytes
  InconsistentData,     //!< encoder: value cannot be expressed (count mismatch, NUL in a name…)
};

[[nodiscard]] const std::error_category& natnet_category() noexcept;

[[nodiscard]] inline std::error_code make_error_code(NatNetError e) noexcept {
  return {static_cast<int>(e), natnet_category()};
}

}  // namespace legik::natnet

template <>
struct std::is_error_code_enum<legik::natnet::NatNetError> : std::true_type {};
