#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "config/chain_config.hpp"

namespace legik {

//! nlohmann's exception text without its "[json.exception.parse_error.101] " prefix.
[[nodiscard]] std::string without_json_prefix(std::string_view what);

//! Parses the JSON text of a config file (// and /* */ comments allowed). Any JSON error (syntax,
//! a number too large for a double) throws ConfigError with path "" naming it, with line and
//! column for a syntax error.
[[nodiscard]] nlohmann::json parse_config_json(std::string_view text);

//! Parses chain-config JSON text (// and /* */ comments allowed). A syntax error throws
//! ConfigError with path "" and the line and column; content errors carry the JSON pointer path.
[[nodiscard]] ChainConfig parse_chain_config(std::string_view text);

//! Reads and parses a chain-config file. An unreadable file throws ConfigError naming the file.
[[nodiscard]] ChainConfig load_chain_config(const std::filesystem::path& path);

}  // namespace legik
