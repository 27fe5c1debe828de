#include "server/natnet_capture.hpp"

#include <fstream>
#include <sstream>
#include <string>

#include "protocol/file_error.hpp"
#include "protocol/natnet_parser.hpp"

namespace legik::server {
namespace {

namespace nn = natnet;

constexpr const char* kHeader = "pcap_frame\t";

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool decode_hex(const std::string& hex, std::vector<std::byte>& out) {
  if (hex.size() % 2 != 0) return false;
  out.resize(hex.size() / 2);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int hi = hex_digit(hex[2 * i]);
    const int lo = hex_digit(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    out[i] = static_cast<std::byte>(hi * 16 + lo);
  }
  return true;
}

//! Files one datagram of the capture under what it is.
void keep(CapturedStream& stream, std::vector<std::byte>& payload, double time) {
  nn::PacketHeader header;
  if (nn::parse_header(payload, header)) return;
  if (header.id == static_cast<std::uint16_t>(nn::MessageId::FrameOfData)) {
    stream.frames.push_back(std::move(payload));
    stream.times.push_back(time);
  } else if (header.id == static_cast<std::uint16_t>(nn::MessageId::ModelDef)) {
    stream.model_def = std::move(payload);
  } else if (header.id == static_cast<std::uint16_t>(nn::MessageId::ServerInfo)) {
    nn::ServerInfo info;
    if (nn::parse_server_info(payload, info, nn::ParseMode::Lenient).ok()) {
      stream.version = {info.sender.natnet_version[0], info.sender.natnet_version[1]};
    }
  }
}

}  // namespace

bool is_capture_tsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  return std::getline(in, line) && line.rfind(kHeader, 0) == 0;
}

CapturedStream load_capture_tsv(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::ifstream in(path);
  if (!in) throw FileError(source, "cannot open");
  std::string line;
  if (!std::getline(in, line) || line.rfind(kHeader, 0) != 0) {
    throw FileError(source, "line 1: not a NatNet payload TSV (expected a pcap_frame header)");
  }
  CapturedStream stream;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::istringstream row(line);
    std::string frame, src, src_port, dst, dst_port, hex;
    double time = 0.0;
    std::vector<std::byte> payload;
    if (!(row >> frame >> time >> src >> src_port >> dst >> dst_port >> hex) ||
        !decode_hex(hex, payload)) {
      throw FileError(source, "line " + std::to_string(number) +
                                  ": expected 7 tab-separated fields ending in hex payload");
    }
    keep(stream, payload, time);
  }
  if (stream.frames.empty()) throw FileError(source, "no NAT_FRAMEOFDATA packets to replay");
  if (!nn::is_supported(stream.version)) {
    throw FileError(source, "its SERVERINFO names an unsupported NatNet " +
                                stream.version.to_string());
  }
  return stream;
}

}  // namespace legik::server
