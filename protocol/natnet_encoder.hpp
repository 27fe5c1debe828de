#pragma once

// NatNet encoding: the exact inverse of protocol/natnet_parser.hpp (both walk the same layout
// code). Each function clears `out` (keeping its capacity) and writes one whole datagram.

#include <cstddef>
#include <system_error>
#include <vector>

#include "protocol/natnet_error.hpp"
#include "protocol/natnet_types.hpp"
#include "protocol/natnet_version.hpp"

namespace legik::natnet {

//! NAT_FRAMEOFDATA in stream version `version`. Fields the version lacks are not written.
[[nodiscard]] std::error_code encode_frame(const Frame& frame, NatNetVersion version,
                                           std::vector<std::byte>& out);

//! NAT_MODELDEF in stream version `version`.
[[nodiscard]] std::error_code encode_model_def(const ModelDef& model, NatNetVersion version,
                                               std::vector<std::byte>& out);

//! Any message; `version` matters for FRAMEOFDATA and MODELDEF only.
[[nodiscard]] std::error_code encode_message(const Message& message, NatNetVersion version,
                                             std::vector<std::byte>& out);

}  // namespace legik::natnet
