#pragma once

// NatNet messages as JSON for `legik natnet dump --json`: the spec's field names in snake_case.

#include <nlohmann/json.hpp>

#include "protocol/natnet_types.hpp"

namespace legik::cli {

[[nodiscard]] nlohmann::json to_json(const natnet::Frame& frame);
[[nodiscard]] nlohmann::json to_json(const natnet::ModelDef& model);
[[nodiscard]] nlohmann::json to_json(const natnet::ServerInfo& info);
//! Any message, with "message" set to its snake_case name.
[[nodiscard]] nlohmann::json to_json(const natnet::Message& message);

//! Indented "key: value" text of a JSON value (the non-JSON dump output).
[[nodiscard]] std::string to_text(const nlohmann::json& value);

}  // namespace legik::cli
