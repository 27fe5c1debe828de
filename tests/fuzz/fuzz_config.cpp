// libFuzzer target for the config loaders: the same bytes go to legik solve's chain config
// (parse_chain_config) and to legikd's config (parse_server_config: chain keys + server keys,
// then validate). Each either returns a config or throws legik::ConfigError; any other exception,
// a crash or a sanitizer report is a bug. A config that loads prints (to_json) to JSON that loads
// back to the same config: legikd's --print-config and its flag merging rely on that.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "config/config_error.hpp"
#include "config/load_config.hpp"
#include "server/server_config.hpp"

namespace {

std::size_t constraint_count(const legik::ChainConfig& c) {
  return (c.left ? c.left->constraints.size() : 0) + (c.right ? c.right->constraints.size() : 0);
}

// to_json writes constraints as an object keyed by joint, so printing can lose one: count them.
void check_same(const legik::ChainConfig& a, const legik::ChainConfig& b) {
  if (legik::to_json(a).dump() != legik::to_json(b).dump()) std::abort();
  if (constraint_count(a) != constraint_count(b)) std::abort();
}

void chain_config(std::string_view text) {
  legik::ChainConfig config;
  try {
    config = legik::parse_chain_config(text);
  } catch (const legik::ConfigError&) {
    return;  // rejected with its JSON path: the expected outcome for most inputs
  }
  const std::string printed = legik::to_json(config).dump();
  check_same(config, legik::parse_chain_config(printed));  // must not throw
}

void server_config(std::string_view text) {
  legik::server::ServerConfig config;
  try {
    config = legik::server::parse_server_config(text);
  } catch (const legik::ConfigError&) {
    return;
  }
  const std::string printed = legik::server::to_json(config).dump();
  const auto back = legik::server::parse_server_config(printed);  // must not throw
  if (legik::server::to_json(back).dump() != printed) std::abort();
  check_same(config.chains, back.chains);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  chain_config(text);
  server_config(text);
  return 0;
}
