#include "config/load_config.hpp"

#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "config/config_error.hpp"

namespace legik {

std::string without_json_prefix(std::string_view what) {
  if (what.rfind("[json.exception.", 0) == 0) {
    if (const auto pos = what.find("] "); pos != std::string_view::npos) what.remove_prefix(pos + 2);
  }
  return std::string(what);
}

nlohmann::json parse_config_json(std::string_view text) {
  try {
    return nlohmann::json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/true,
                                 /*ignore_comments=*/true);
  } catch (const nlohmann::json::exception& e) {
    // parse_error (syntax) or out_of_range (a number that overflows a double, e.g. 1e400);
    // the line/column detail stays.
    throw ConfigError("", "invalid JSON: " + without_json_prefix(e.what()));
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
