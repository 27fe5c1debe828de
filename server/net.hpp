#pragma once

// Namespace aliases for Boost.Asio (Beast stays in http_session.cpp and ws_session.cpp).

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ip/udp.hpp>

namespace legik::server {
namespace asio = boost::asio;
using tcp = boost::asio::ip::tcp;
using udp = boost::asio::ip::udp;
}  // namespace legik::server
