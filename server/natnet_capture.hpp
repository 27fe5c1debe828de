#pragma once

// A captured NatNet session (the payload TSV: pcap frame, time, src ip/port, dst ip/port, hex)
// for verbatim replay by the emulator. Only the payload bytes and their timing are used: the
// addresses in a capture are never sent to.

#include <cstddef>
#include <filesystem>
#include <vector>

#include "protocol/natnet_version.hpp"

namespace legik::server {

struct CapturedStream {
  std::vector<std::vector<std::byte>> frames;  //!< NAT_FRAMEOFDATA datagrams, verbatim
  std::vector<double> times;                   //!< capture time of each frame, seconds
  std::vector<std::byte> model_def;            //!< the capture's NAT_MODELDEF datagram (or empty)
  natnet::NatNetVersion version{3, 0};         //!< from the capture's NAT_SERVERINFO
};

//! True when the file starts with the payload TSV header ("pcap_frame\t...").
[[nodiscard]] bool is_capture_tsv(const std::filesystem::path& path);

//! Reads a payload TSV; throws legik::FileError naming the line and the fault.
[[nodiscard]] CapturedStream load_capture_tsv(const std::filesystem::path& path);

}  // namespace legik::server
