#pragma once

// What the NatNet loopback tests share: a small moving recording, client options with short
// timers, and a bounded io_context loop.

#include <chrono>
#include <cmath>
#include <cstdint>

#include <boost/asio/io_context.hpp>

#include "protocol/trial.hpp"
#include "server/natnet_client.hpp"

namespace legik::test {

//! A small recording built in code: 4 moving markers at 500 Hz, 60 frames; with `gaps`, the
//! third is missing every 7th frame.
inline Trial moving_trial(bool gaps) {
  Trial t;
  t.source = "synthetic.trc";
  t.format = "trc";
  t.labels = {"LASI", "RASI", "LKNE", "RKNE"};
  t.rate = 500.0;
  t.first_frame = 1;
  t.frame_count = 60;
  for (std::size_t k = 0; k < t.frame_count; ++k) {
    for (std::size_t i = 0; i < t.labels.size(); ++i) {
      const double a = 0.1 * static_cast<double>(k) + static_cast<double>(i);
      Marker m{std::cos(a), 0.9 + 0.01 * static_cast<double>(i), std::sin(a)};
      if (gaps && i == 2 && k % 7 == 0) m = Marker::missing();
      t.markers.push_back(m);
    }
  }
  return t;
}

//! Runs `io` in 5 ms slices until `pred()` holds or `limit` has passed; returns `pred()`.
template <class Pred>
bool run_until(boost::asio::io_context& io, Pred pred, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!pred() && std::chrono::steady_clock::now() < deadline) {
    io.restart();
    io.run_for(std::chrono::milliseconds(5));
  }
  return pred();
}

//! A unicast client of 127.0.0.1:`port` with 50 ms keep-alives and a short server timeout.
inline server::NatNetClientOptions loopback_client_options(std::uint16_t port,
                                                   std::chrono::milliseconds server_timeout) {
  server::NatNetClientOptions o;
  o.command_port = port;
  o.keepalive_interval = std::chrono::milliseconds(50);
  o.server_timeout = server_timeout;
  return o;
}

}  // namespace legik::test
