#include "protocol/natnet_error.hpp"

#include <string>

namespace legik::natnet {
namespace {

class NatNetCategory final : public std::error_category {
 public:
  [[nodiscard]] const char* name() const noexcept override { return "natnet"; }
  [[nodiscard]] std::string message(int value) const override {
    switch (static_cast<NatNetError>(value)) {
      case NatNetError::Truncated: return "packet truncated: a field runs past the payload end";
      case NatNetError::HeaderTooShort: return "datagram shorter than the 4-byte NatNet header";
      case NatNetError::LengthMismatch: return "datagram length does not match nDataBytes";
      case NatNetError::TrailingBytes: return "unparsed bytes after the message";
      case NatNetError::BadCount: return "count negative, over its limit or beyond the payload";
      case NatNetError::BadString: return "string without NUL within its limit";
      case NatNetError::BadEndOfData: return "end-of-data tag is not 0";
      case NatNetError::BlockSizeMismatch: return "block byte count disagrees with its contents";
      case NatNetError::UnknownDescription: return "unknown data description type";
      case NatNetError::UnknownMessage: return "unknown message id";
      case NatNetError::WrongMessage: return "packet is not the expected message";
      case NatNetError::BadPayloadSize: return "wrong payload size for this message";
      case NatNetError::UnsupportedVersion: return "unsupported NatNet version (need 2.0 to 4.x)";
      case NatNetError::PayloadTooLarge: return "payload larger than 65535 bytes";
      case NatNetError::InconsistentData: return "message cannot be encoded (inconsistent fields)";
    }
    return "unknown natnet error " + std::to_string(value);
  }
};

}  // namespace

const std::error_category& natnet_category() noexcept {
  static const NatNetCategory category;
  return category;
}

}  // namespace legik::natnet
