// load_trial(): picks the reader by content (C3D or TRC), never by the file extension.
#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <string>
#include <string_view>

#include "protocol/c3d_file.hpp"
#include "protocol/file_error.hpp"
#include "protocol/trc_reader.hpp"
#include "protocol/trial.hpp"

namespace legik {
namespace {

//! Bytes looked at to tell the formats apart (one C3D header block).
constexpr std::size_t kSniffBytes = 512;
//! Byte 1 of every C3D file (the header's key word 0x50).
constexpr unsigned char kC3dKey = 0x50;

//! True when the bytes hold control characters no text export contains (C3D header words do).
bool is_binary(std::string_view bytes) {
  return std::any_of(bytes.begin(), bytes.end(), [](char ch) {
    const auto c = static_cast<unsigned char>(ch);
    return c < 0x09 || (c > 0x0D && c < 0x20);
  });
}

std::string hex_byte(unsigned char c) {
  std::array<char, 8> buf{};
  std::snprintf(buf.data(), buf.size(), "0x%02X", c);
  return buf.data();
}

}  // namespace

Trial load_trial(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(source, "cannot open");
  std::string head(kSniffBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  in.close();

  if (head.size() >= 2 && static_cast<unsigned char>(head[1]) == kC3dKey && is_binary(head)) {
    return to_trial(read_c3d(path));
  }
  if (looks_like_trc(head)) return read_trc(path);
  if (head.empty()) throw FileError(source, "empty file: neither C3D nor TRC", 0);
  const std::string byte1 = head.size() >= 2 ? hex_byte(static_cast<unsigned char>(head[1])) : "missing";
  throw FileError(source,
                  "neither a C3D file (byte 1 is " + byte1 + ", expected 0x50) nor a TRC file "
                  "(it does not start with PathFileType)",
                  1);
}

}  // namespace legik
