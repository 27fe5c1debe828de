#include "server/http_routes.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>

#include <nlohmann/json.hpp>

namespace legik::server {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// "http://host:port/..." -> "host:port" (lower case is left to the client: hosts compare exactly).
std::string_view origin_authority(std::string_view origin) {
  const auto scheme = origin.find("://");
  if (scheme == std::string_view::npos) return {};
  std::string_view rest = origin.substr(scheme + 3);
  return rest.substr(0, rest.find('/'));
}

// "127.0.0.1:8080" -> "127.0.0.1", "[::1]:8080" -> "::1", "localhost" -> "localhost".
std::string_view authority_host(std::string_view authority) {
  if (authority.starts_with('[')) return authority.substr(1, authority.find(']') - 1);
  return authority.substr(0, authority.rfind(':'));
}

// A name no DNS answer can rebind: an IP literal or localhost. A page of evil.example whose
// name an attacker re-points to 127.0.0.1 sends Origin and Host evil.example: refused.
bool is_literal_host(std::string_view host) {
  if (host == "localhost") return true;
  boost::system::error_code ec;
  (void)asio::ip::make_address(std::string(host), ec);
  return !ec;
}

}  // namespace

bool origin_allowed(std::string_view origin, std::string_view host,
                    const std::vector<std::string>& allowed) {
  if (origin.empty()) return true;  // not a browser: the Origin check protects browsers only
  for (const std::string& a : allowed) {
    if (a == "*" || a == origin) return true;
  }
  if (!allowed.empty()) return false;
  const std::string_view authority = origin_authority(origin);
  return !authority.empty() && authority == host && is_literal_host(authority_host(authority));
}

bool host_allowed(std::string_view host, const std::vector<std::string>& allowed) {
  host = trim(host);
  if (host.empty()) return true;  // HTTP/1.0 tools; a browser always sends Host
  std::string name(authority_host(host));
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (is_literal_host(name)) return true;
  for (std::string a : allowed) {
    std::transform(a.begin(), a.end(), a.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
    if (a == "*" || a == name) return true;
  }
  return false;
}

bool offers_subprotocol(std::string_view header, std::string_view protocol) {
  while (!header.empty()) {
    const auto comma = header.find(',');
    if (trim(header.substr(0, comma)) == protocol) return true;
    if (comma == std::string_view::npos) break;
    header.remove_prefix(comma + 1);
  }
  return false;
}

std::string health_json(const ServerContext& ctx) {
  const auto uptime = std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx.started);
  const Counters& c = ctx.metrics.counters;
  const nlohmann::json j = {
      {"status", ctx.stopping ? "stopping" : "ok"},
      {"server", ctx.server_name},
      {"session", ctx.info.session},
      {"source",
       {{"kind", ctx.info.source.kind},
        {"name", ctx.info.source.name},
        {"rate_hz", ctx.info.source.rate_hz},
        {"state", ctx.source_state()}}},
      {"frames", c.frames_published},
      {"frames_in", c.frames_in},
      {"dropped", c.frames_dropped},
      {"clients", c.clients},
      {"sessions", ctx.live_sessions.load()},
      {"uptime_s", uptime.count()}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace legik::server
