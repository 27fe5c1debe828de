#pragma once

// Test helpers: whole files and hex text as byte vectors, and the captured Motive payload TSV.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace legik::test {

[[nodiscard]] inline std::vector<std::byte> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> bytes(chars.size());
  for (std::size_t i = 0; i < chars.size(); ++i) bytes[i] = static_cast<std::byte>(chars[i]);
  return bytes;
}

[[nodiscard]] inline std::vector<std::byte> hex_to_bytes(const std::string& hex) {
  if (hex.size() % 2 != 0) throw std::runtime_error("odd hex length");
  std::vector<std::byte> bytes(hex.size() / 2);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<std::byte>(std::stoul(hex.substr(2 * i, 2), nullptr, 16));
  }
  return bytes;
}

//! One row of python_natnet/raw/traffic_udp_payloads.tsv.
struct CapturedPacket {
  int pcap_frame = 0;
  double time_s = 0.0;
  std::string src_ip;
  int src_port = 0;
  std::string dst_ip;
  int dst_port = 0;
  std::vector<std::byte> payload;
};

[[nodiscard]] inline std::vector<CapturedPacket> read_payload_tsv(
    const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::vector<CapturedPacket> packets;
  std::string line;
  std::getline(in, line);  // header row
  while (std::getline(in, line)) {
    std::istringstream row(line);
    CapturedPacket p;
    std::string hex;
    row >> p.pcap_frame >> p.time_s >> p.src_ip >> p.src_port >> p.dst_ip >> p.dst_port >> hex;
    p.payload = hex_to_bytes(hex);
    packets.push_back(std::move(p));
  }
  return packets;
}

}  // namespace legik::test
