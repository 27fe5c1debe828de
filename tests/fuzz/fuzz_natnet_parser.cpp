// libFuzzer target for the NatNet parser (clang -fsanitize=fuzzer,address,undefined).
// Invariants: parsing never crashes or reads out of bounds, in every version and mode; and
// whatever parses strictly re-encodes to bytes that parse to the same bytes again.
// Build and run (seeds: the shared packets):
//   clang++-14 -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -I. \
//     tests/fuzz/fuzz_natnet_parser.cpp protocol/natnet_{parser,encoder,types,error}.cpp -o fuzz
//   mkdir corpus && cp ../shared/data/natnet/*/*.bin corpus/ && ./fuzz -max_total_time=600 corpus
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "protocol/natnet_encoder.hpp"
#include "protocol/natnet_parser.hpp"

namespace nn = legik::natnet;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> packet(reinterpret_cast<const std::byte*>(data), size);
  static const nn::NatNetVersion kVersions[] = {{2, 5}, {2, 6}, {2, 9}, {3, 0}, {4, 0}, {4, 1}, {4, 2}};
  static nn::Frame frame;  // reused, as the client does
  std::vector<std::byte> once;
  std::vector<std::byte> twice;
  for (const auto v : kVersions) {
    (void)nn::parse_frame(packet, v, frame, nn::ParseMode::Lenient);
    nn::Message message;
    if (!nn::parse_message(packet, v, message, nn::ParseMode::Strict).ok()) continue;
    if (nn::encode_message(message, v, once)) continue;  // e.g. too large to re-encode
    nn::Message again;
    if (!nn::parse_message(once, v, again, nn::ParseMode::Strict).ok()) __builtin_trap();
    if (nn::encode_message(again, v, twice) || twice != once) __builtin_trap();
  }
  return 0;
}
