#pragma once

// Accepts TCP connections on the listen address and hands each to an HTTP session.

#include <boost/asio/steady_timer.hpp>

#include "server/net.hpp"
#include "server/server_context.hpp"

namespace legik::server {

class WsListener {
 public:
  explicit WsListener(ServerContext& ctx) : ctx_(ctx), acceptor_(ctx.io), retry_(ctx.io) {}
  //! Binds and listens. Port 0 picks a free port: the returned endpoint has the real one.
  //! Throws std::system_error naming the address when it cannot bind.
  tcp::endpoint open(const tcp::endpoint& endpoint);
  void start();
  //! Stops accepting (sessions already open are not touched).
  void stop() noexcept;

 private:
  void do_accept();

  ServerContext& ctx_;
  tcp::acceptor acceptor_;
  asio::steady_timer retry_;  //!< backs off after an accept error (e.g. out of descriptors)
};

}  // namespace legik::server
