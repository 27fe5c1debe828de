#include "protocol/natnet_encoder.hpp"

#include <cstdint>
#include <type_traits>

#include "protocol/natnet_layout_frame.hpp"
#include "protocol/natnet_layout_model.hpp"

namespace legik::natnet {
namespace {

using detail::WriteIo;

//! Writes the header, runs `body` for the payload, then patches nDataBytes.
template <class Fn>
std::error_code encode_with(MessageId id, std::vector<std::byte>& out, Fn&& body) {
  out.clear();
  WriteIo io(out);
  io.value(static_cast<std::uint16_t>(id));
  io.value(std::uint16_t{0});
  body(io);
  if (!io.ok()) return make_error_code(io.error());
  const std::size_t payload = out.size() - kHeaderBytes;
  if (payload > kMaxPayloadBytes) return make_error_code(NatNetError::PayloadTooLarge);
  io.writer().patch(2, static_cast<std::uint16_t>(payload));
  return {};
}

void sender_or_nothing(WriteIo& io, const std::optional<Sender>& s) {
  if (s) detail::sender(io, *s);
}

//! The payload of each message alternative.
template <class M>
void message_body(WriteIo& io, const M& m, NatNetVersion v) {
  if constexpr (std::is_same_v<M, Connect>) {
    if (m.options && !m.sender) io.fail(NatNetError::InconsistentData);
    sender_or_nothing(io, m.sender);
    if (m.options) {
      io.value(m.options->subscribed_data_only);
      for (auto b : m.options->bitstream_version) io.value(b);
    }
    io.writer().write_bytes(m.trailing);
  } else if constexpr (std::is_same_v<M, ServerInfo>) {
    detail::sender(io, m.sender);
    if (m.has_connection_info) detail::server_info_tail(io, m);
  } else if constexpr (std::is_same_v<M, Request>) {
    io.writer().write_cstr(m.command);
  } else if constexpr (std::is_same_v<M, Response> || std::is_same_v<M, UnrecognizedRequest>) {
    io.writer().write_bytes(m.payload);
  } else if constexpr (std::is_same_v<M, ModelDef>) {
    detail::model_def(io, m, v);
  } else if constexpr (std::is_same_v<M, Frame>) {
    detail::frame(io, m, v);
  } else if constexpr (std::is_same_v<M, MessageString>) {
    io.writer().write_cstr(m.text);
  } else if constexpr (std::is_same_v<M, EchoRequest>) {
    io.value(m.client_timestamp);
  } else if constexpr (std::is_same_v<M, EchoResponse>) {
    io.value(m.request_timestamp);
    io.value(m.server_receive_ticks);
  } else if constexpr (std::is_same_v<M, Discovery>) {
    detail::sender(io, m.sender);
  }
  // RequestModelDef, RequestFrameOfData, Disconnect, KeepAlive, DisconnectByTimeout: empty.
}

std::error_code check_version(NatNetVersion v) {
  return is_supported(v) ? std::error_code{} : make_error_code(NatNetError::UnsupportedVersion);
}

}  // namespace

std::error_code encode_frame(const Frame& frame, NatNetVersion version,
                             std::vector<std::byte>& out) {
  if (auto ec = check_version(version)) return ec;
  return encode_with(MessageId::FrameOfData, out,
                     [&](WriteIo& io) { detail::frame(io, frame, version); });
}

std::error_code encode_model_def(const ModelDef& model, NatNetVersion version,
                                 std::vector<std::byte>& out) {
  if (auto ec = check_version(version)) return ec;
  return encode_with(MessageId::ModelDef, out,
                     [&](WriteIo& io) { detail::model_def(io, model, version); });
}

std::error_code encode_message(const Message& message, NatNetVersion version,
                               std::vector<std::byte>& out) {
  const MessageId id = message_id(message);
  if (id == MessageId::FrameOfData || id == MessageId::ModelDef) {
    if (auto ec = check_version(version)) return ec;
  }
  return encode_with(id, out, [&](WriteIo& io) {
    std::visit([&](const auto& m) { message_body(io, m, version); }, message);
  });
}

}  // namespace legik::natnet
