#include "protocol/natnet_parser.hpp"

#include <optional>
#include <string_view>
#include <utility>

#include "protocol/natnet_layout_frame.hpp"
#include "protocol/natnet_layout_model.hpp"

namespace legik::natnet {
namespace {

using detail::ReadIo;

std::error_code to_code(NatNetError e) {
  return e == NatNetError{} ? std::error_code{} : make_error_code(e);
}

//! Checks the header against the datagram, then runs `body` over the payload.
template <class Fn>
ParseResult parse_with(std::span<const std::byte> packet, std::optional<MessageId> expected,
                       ParseMode mode, Fn&& body) {
  ParseResult result;
  PacketHeader header;
  if (auto ec = parse_header(packet, header)) {
    result.error = ec;
    return result;
  }
  if (expected && header.id != static_cast<std::uint16_t>(*expected)) {
    result.error = make_error_code(NatNetError::WrongMessage);
    return result;
  }
  const std::size_t have = packet.size() - kHeaderBytes;
  if (have < header.payload_bytes || (have > header.payload_bytes && mode == ParseMode::Strict)) {
    result.error = make_error_code(NatNetError::LengthMismatch);
    return result;
  }
  if (have > header.payload_bytes) result.warning = make_error_code(NatNetError::LengthMismatch);

  ReadIo io(packet.subspan(kHeaderBytes, header.payload_bytes), mode);
  body(io, header);
  if (io.ok() && io.remaining() > 0) io.soft(NatNetError::TrailingBytes);
  result.error = to_code(io.error());
  if (!result.warning) result.warning = to_code(io.warning());
  result.consumed = io.offset();
  return result;
}

ParseResult unsupported_version() {
  ParseResult result;
  result.error = make_error_code(NatNetError::UnsupportedVersion);
  return result;
}

//! Text up to the first NUL anywhere in the rest of the payload.
void rest_cstr(ReadIo& io, std::string& out) {
  std::string_view view;
  if (!io.ok()) return;
  if (!io.reader().read_cstr(view, io.remaining())) {
    io.fail(NatNetError::BadString);
    return;
  }
  out.assign(view);
}

void rest_bytes(ReadIo& io, std::vector<std::byte>& out) {
  std::span<const std::byte> rest;
  (void)io.reader().read_bytes(rest, io.remaining());
  out.assign(rest.begin(), rest.end());
}

void connect_body(ReadIo& io, Connect& c) {
  c.sender.reset();
  c.options.reset();
  if (io.remaining() >= kSenderBytes) detail::sender(io, c.sender.emplace());
  if (c.sender && io.remaining() >= 5) {
    auto& options = c.options.emplace();
    io.value(options.subscribed_data_only);
    for (auto& b : options.bitstream_version) io.value(b);
  }
  rest_bytes(io, c.trailing);
}

void server_info_body(ReadIo& io, ServerInfo& info) {
  info = ServerInfo{};
  detail::sender(io, info.sender);
  info.has_connection_info = io.ok() && io.remaining() >= 15;
  if (info.has_connection_info) detail::server_info_tail(io, info);
}

//! Fills the Message alternative for a known id; false for an unknown id.
bool message_body(ReadIo& io, std::uint16_t id, NatNetVersion v, Message& m) {
  switch (static_cast<MessageId>(id)) {
    case MessageId::Connect: connect_body(io, m.emplace<Connect>()); return true;
    case MessageId::ServerInfo: server_info_body(io, m.emplace<ServerInfo>()); return true;
    case MessageId::Request: rest_cstr(io, m.emplace<Request>().command); return true;
    case MessageId::Response: rest_bytes(io, m.emplace<Response>().payload); return true;
    case MessageId::RequestModelDef: m.emplace<RequestModelDef>(); return true;
    case MessageId::ModelDef: detail::model_def(io, m.emplace<ModelDef>(), v); return true;
    case MessageId::RequestFrameOfData: m.emplace<RequestFrameOfData>(); return true;
    case MessageId::FrameOfData: detail::frame(io, m.emplace<Frame>(), v); return true;
    case MessageId::MessageString: rest_cstr(io, m.emplace<MessageString>().text); return true;
    case MessageId::Disconnect: m.emplace<Disconnect>(); return true;
    case MessageId::KeepAlive: m.emplace<KeepAlive>(); return true;
    case MessageId::DisconnectByTimeout: m.emplace<DisconnectByTimeout>(); return true;
    case MessageId::EchoRequest:
      io.value(m.emplace<EchoRequest>().client_timestamp);
      return true;
    case MessageId::EchoResponse: {
      auto& echo = m.emplace<EchoResponse>();
      io.value(echo.request_timestamp);
      io.value(echo.server_receive_ticks);
      return true;
    }
    case MessageId::Discovery: detail::sender(io, m.emplace<Discovery>().sender); return true;
    case MessageId::UnrecognizedRequest:
      rest_bytes(io, m.emplace<UnrecognizedRequest>().payload);
      return true;
  }
  return false;
}

bool needs_version(std::uint16_t id) {
  return id == static_cast<std::uint16_t>(MessageId::FrameOfData) ||
         id == static_cast<std::uint16_t>(MessageId::ModelDef);
}

}  // namespace

std::error_code parse_header(std::span<const std::byte> packet, PacketHeader& header) noexcept {
  ByteReader reader(packet);
  if (!reader.read(header.id) || !reader.read(header.payload_bytes)) {
    return make_error_code(NatNetError::HeaderTooShort);
  }
  return {};
}

ParseResult parse_frame(std::span<const std::byte> packet, NatNetVersion version, Frame& frame,
                        ParseMode mode) {
  if (!is_supported(version)) return unsupported_version();
  return parse_with(packet, MessageId::FrameOfData, mode,
                    [&](ReadIo& io, const PacketHeader&) { detail::frame(io, frame, version); });
}

ParseResult parse_model_def(std::span<const std::byte> packet, NatNetVersion version,
                            ModelDef& model, ParseMode mode) {
  if (!is_supported(version)) return unsupported_version();
  return parse_with(packet, MessageId::ModelDef, mode, [&](ReadIo& io, const PacketHeader&) {
    detail::model_def(io, model, version);
  });
}

ParseResult parse_server_info(std::span<const std::byte> packet, ServerInfo& info,
                              ParseMode mode) {
  return parse_with(packet, MessageId::ServerInfo, mode,
                    [&](ReadIo& io, const PacketHeader&) { server_info_body(io, info); });
}

ParseResult parse_message(std::span<const std::byte> packet, NatNetVersion version,
                          Message& message, ParseMode mode) {
  PacketHeader header;
  if (parse_header(packet, header) == std::error_code{} && needs_version(header.id) &&
      !is_supported(version)) {
    return unsupported_version();
  }
  return parse_with(packet, std::nullopt, mode, [&](ReadIo& io, const PacketHeader& h) {
    if (!message_body(io, h.id, version, message)) io.fail(NatNetError::UnknownMessage);
  });
}

}  // namespace legik::natnet
