#pragma once

// The transport- and solver-free part of {"op":"set_algorithm",...}: which algorithm and variant
// a request names, checked against the chains that run now. Shared by SwitchableSolver and the
// client-message fuzz target.

#include <span>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "server/stream_types.hpp"

namespace legik::server {

struct SwitchRequest {
  std::string algorithm;
  std::string variant;
};

//! The algorithm and variant `msg` asks for (a key left out keeps what `now` runs). Throws
//! std::invalid_argument naming the problem: neither key, a key that is no string, a name not in
//! `algorithms` / `variants`, or another variant for a model that has none (tracked).
[[nodiscard]] SwitchRequest parse_switch_request(const nlohmann::json& msg, const ChainInfo& now,
                                                 std::span<const std::string_view> algorithms,
                                                 std::span<const std::string_view> variants);

}  // namespace legik::server
