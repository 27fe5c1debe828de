#include "server/ws_listener.hpp"

#include <system_error>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "server/http_session.hpp"

namespace legik::server {

tcp::endpoint WsListener::open(const tcp::endpoint& endpoint) {
  boost::system::error_code ec;
  const auto fail = [&](const char* what) {
    throw std::system_error(ec, fmt::format("cannot {} {}:{}", what,
                                            endpoint.address().to_string(), endpoint.port()));
  };
  acceptor_.open(endpoint.protocol(), ec);
  if (ec) fail("open");
  acceptor_.set_option(asio::socket_base::reuse_address(true), ec);
  if (ec) fail("set options on");
  acceptor_.bind(endpoint, ec);
  if (ec) fail("listen on");
  acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) fail("listen on");
  return acceptor_.local_endpoint();
}

void WsListener::start() { do_accept(); }

void WsListener::stop() noexcept {
  boost::system::error_code ignored;
  acceptor_.close(ignored);
  retry_.cancel();
}

void WsListener::do_accept() {
  acceptor_.async_accept(ctx_.io, [this](boost::system::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !acceptor_.is_open()) return;
    if (ec) {
      spdlog::warn("accept: {}", ec.message());
      retry_.expires_after(std::chrono::milliseconds(100));
      retry_.async_wait([this](boost::system::error_code e) {
        if (!e && acceptor_.is_open()) do_accept();
      });
      return;
    }
    {
      boost::system::error_code ignored;
      socket.set_option(tcp::no_delay(true), ignored);
      start_http_session(std::move(socket), ctx_);
    }
    do_accept();
  });
}

}  // namespace legik::server
