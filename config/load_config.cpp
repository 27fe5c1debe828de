#include "config/load_config.hpp"

#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "config/config_error.hpp"

namespace legik {

nlohmann::json parse_config_json(std::string_view text) {
  try {
    return nlohmann::json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/true,
                                 /*ignore_comments=*/true);
  } catch (const nlohmann::json::exception& e) {
    // parse_error (syntax) or out_of_range (a number that overflows a double, e.g. 1e400).
    // Drop nlohmann's "[json.exception.parse_error.101] " prefix; keep its line/column detail.
    std::string what = e.what();
    if (const auto pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
    throw ConfigError("", "invalid JSON: " + what);
  }
}

ChainConfig parse_chain_config(std::string_view text) { return chain_config_from_json(parse_config_json(text)); }

ChainConfig load_chain_config(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("", "cannot open config file " + path.string());
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError("", "cannot read config file " + path.string());
  return parse_chain_config(text.str());
}

}  // namespace legik
