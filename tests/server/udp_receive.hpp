#pragma once

// Drains a test's loopback UDP receiver: every datagram waiting now, in arrival order.

#include <array>
#include <string>
#include <vector>

#include "server/net.hpp"

namespace legik::test {

inline std::vector<std::string> receive_all(server::udp::socket& rx) {
  std::vector<std::string> out;
  rx.non_blocking(true);
  std::array<char, 65536> buf{};
  for (;;) {
    boost::system::error_code ec;
    const std::size_t n = rx.receive(boost::asio::buffer(buf), 0, ec);
    if (ec) break;
    out.emplace_back(buf.data(), n);
  }
  return out;
}

}  // namespace legik::test
