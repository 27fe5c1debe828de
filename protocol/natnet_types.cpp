#include "protocol/natnet_types.hpp"

#include <charconv>
#include <cstring>

#include "protocol/byte_reader.hpp"
#include "protocol/byte_writer.hpp"
#include "protocol/natnet_version.hpp"

namespace legik::natnet {

std::string NatNetVersion::to_string() const {
  return std::to_string(major) + "." + std::to_string(minor);
}

std::optional<NatNetVersion> NatNetVersion::parse(std::string_view text) {
  std::array<unsigned, 2> parts{};
  const char* p = text.data();
  const char* end = text.data() + text.size();
  for (std::size_t i = 0; i < parts.size(); ++i) {
    auto [next, ec] = std::from_chars(p, end, parts[i]);
    if (ec != std::errc{} || parts[i] > 255) return std::nullopt;
    p = next;
    if (i == 0) {
      if (p == end || *p != '.') return std::nullopt;
      ++p;
    }
  }
  // Optional ".build.revision": digits and dots only.
  for (; p != end; ++p) {
    if (*p != '.' && (*p < '0' || *p > '9')) return std::nullopt;
  }
  return NatNetVersion{static_cast<std::uint8_t>(parts[0]), static_cast<std::uint8_t>(parts[1])};
}

std::optional<std::int32_t> Response::as_int32() const noexcept {
  std::int32_t v = 0;
  ByteReader reader(payload);
  if (payload.size() != 4 || !reader.read(v)) return std::nullopt;
  return v;
}

std::optional<float> Response::as_float() const noexcept {
  float v = 0.0F;
  ByteReader reader(payload);
  if (payload.size() != 4 || !reader.read(v)) return std::nullopt;
  return v;
}

std::optional<std::string> Response::as_string() const {
  std::string_view view;
  ByteReader reader(payload);
  if (!reader.read_cstr(view, payload.size())) return std::nullopt;
  return std::string(view);
}

Response Response::from_int32(std::int32_t v) {
  Response r;
  ByteWriter(r.payload).write(v);
  return r;
}

Response Response::from_float(float v) {
  Response r;
  ByteWriter(r.payload).write(v);
  return r;
}

Response Response::from_string(const std::string& s) {
  Response r;
  ByteWriter(r.payload).write_cstr(s);
  return r;
}

MessageId message_id(const Message& message) noexcept {
  static constexpr std::array<MessageId, std::variant_size_v<Message>> kIds{
      MessageId::Connect,       MessageId::ServerInfo,         MessageId::Request,
      MessageId::Response,      MessageId::RequestModelDef,    MessageId::ModelDef,
      MessageId::RequestFrameOfData, MessageId::FrameOfData,   MessageId::MessageString,
      MessageId::Disconnect,    MessageId::KeepAlive,          MessageId::DisconnectByTimeout,
      MessageId::EchoRequest,   MessageId::EchoResponse,       MessageId::Discovery,
      MessageId::UnrecognizedRequest};
  return kIds[message.index()];
}

const char* message_name(std::uint16_t id) noexcept {
  switch (static_cast<MessageId>(id)) {
    case MessageId::Connect: return "connect";
    case MessageId::ServerInfo: return "server_info";
    case MessageId::Request: return "request";
    case MessageId::Response: return "response";
    case MessageId::RequestModelDef: return "request_model_def";
    case MessageId::ModelDef: return "model_def";
    case MessageId::RequestFrameOfData: return "request_frame_of_data";
    case MessageId::FrameOfData: return "frame_of_data";
    case MessageId::MessageString: return "message_string";
    case MessageId::Disconnect: return "disconnect";
    case MessageId::KeepAlive: return "keep_alive";
    case MessageId::DisconnectByTimeout: return "disconnect_by_timeout";
    case MessageId::EchoRequest: return "echo_request";
    case MessageId::EchoResponse: return "echo_response";
    case MessageId::Discovery: return "discovery";
    case MessageId::UnrecognizedRequest: return "unrecognized_request";
  }
  return "unknown";
}

}  // namespace legik::natnet
