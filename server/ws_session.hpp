#pragma once

// One WebSocket client of /stream: hello on accept, subscribe/control replies, a bounded
// drop-oldest frame queue, one write in flight, close 1001 on shutdown, 1009 on an oversize
// message. Only http_session.cpp creates sessions (after its checks).

#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>

#include "server/net.hpp"
#include "server/server_context.hpp"

namespace legik::server {

using HttpRequest = boost::beast::http::request<boost::beast::http::string_body>;

//! Accepts the upgrade `request` on `socket`; `subprotocol` says whether to answer legik.v1.
void start_ws_session(tcp::socket socket, HttpRequest request, bool subprotocol,
                      ServerContext& ctx);

}  // namespace legik::server
