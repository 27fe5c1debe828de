#pragma once

// The transport-free parts of HTTP handling: Origin and subprotocol checks and the body of
// GET /health (the dashboard at / is web_assets.hpp).

#include <string>
#include <string_view>
#include <vector>

#include "server/server_context.hpp"

namespace legik::server {

inline constexpr std::string_view kSubprotocol = "legik.v1";

//! True when a WebSocket upgrade with this Origin header (empty = none sent) may proceed.
//! `host` is the request's Host header ("127.0.0.1:8080"). With an empty `allowed` list the
//! Origin must name the same host:port as Host, by IP address or localhost (a DNS name could be
//! rebound to this machine by the page's owner); otherwise it must be listed (or "*" listed).
[[nodiscard]] bool origin_allowed(std::string_view origin, std::string_view host,
                                  const std::vector<std::string>& allowed);

//! True when a request with this Host header (empty = none sent) may be served: an IP literal
//! or localhost (with any port), or a name in `allowed` (case-insensitive; "*" allows any). A
//! DNS name an attacker points at this machine (DNS rebinding) names itself in Host: refused.
[[nodiscard]] bool host_allowed(std::string_view host, const std::vector<std::string>& allowed);

//! True when the comma-separated Sec-WebSocket-Protocol header lists `protocol`.
[[nodiscard]] bool offers_subprotocol(std::string_view header, std::string_view protocol);

//! GET /health body: {"status":"ok","source":{...},"frames":N,...}.
[[nodiscard]] std::string health_json(const ServerContext& ctx);

}  // namespace legik::server
