#include "server/switch_request.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

namespace legik::server {
namespace {

// The optional string `key` of `msg`, else `fallback`; a present non-string is an error.
std::string string_or(const nlohmann::json& msg, const char* key, const std::string& fallback) {
  const auto it = msg.find(key);
  if (it == msg.end()) return fallback;
  if (!it->is_string()) throw std::invalid_argument(fmt::format("'{}' must be a string", key));
  return it->get<std::string>();
}

void require_one_of(const std::string& value, std::span<const std::string_view> names, const char* key) {
  if (std::find(names.begin(), names.end(), value) == names.end()) {
    throw std::invalid_argument(
        fmt::format("unknown {} '{}' (expected one of: {})", key, value, fmt::join(names, ", ")));
  }
}

}  // namespace

SwitchRequest parse_switch_request(const nlohmann::json& msg, const ChainInfo& now,
                                   std::span<const std::string_view> algorithms,
                                   std::span<const std::string_view> variants) {
  if (!msg.is_object() || (!msg.contains("algorithm") && !msg.contains("variant"))) {
    throw std::invalid_argument("set_algorithm needs 'algorithm' or 'variant'");
  }
  SwitchRequest r{string_or(msg, "algorithm", now.algorithm), string_or(msg, "variant", now.variant)};
  require_one_of(r.algorithm, algorithms, "algorithm");
  require_one_of(r.variant, variants, "variant");
  if (r.variant != now.variant && now.model != "thesis") {
    throw std::invalid_argument(fmt::format("variants apply to the thesis model only (this stream "
                                            "runs the {} model)", now.model));
  }
  return r;
}

}  // namespace legik::server
