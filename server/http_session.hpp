#pragma once

// One TCP connection: HTTP/1.1 requests (GET /, /health, /metrics) until it upgrades to the
// WebSocket stream at /stream.

#include "server/net.hpp"
#include "server/server_context.hpp"

namespace legik::server {

//! Starts serving `socket`; the session keeps itself alive until the connection ends.
void start_http_session(tcp::socket socket, ServerContext& ctx);

}  // namespace legik::server
