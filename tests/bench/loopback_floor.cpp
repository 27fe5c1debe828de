#include "tests/bench/loopback_floor.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <barrier>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

#include "tests/bench/timestamped_recv.hpp"

namespace legik::bench {
namespace {

int checked(int rc, const char* what) {
  if (rc < 0) throw std::runtime_error(std::string(what) + ": " + std::strerror(errno));
  return rc;
}

struct Pair {
  int server = -1;  // the sender's end
  int client = -1;  // the receiver's end
  std::string pending;
  std::vector<std::int64_t> ns;
};

//! The connected pairs; closes every socket when it goes.
struct Pairs {
  std::vector<Pair> v;
  ~Pairs() {
    for (Pair& p : v) {
      if (p.server >= 0) ::close(p.server);
      if (p.client >= 0) ::close(p.client);
    }
  }
};

void connect_pairs(Pairs& pairs, std::size_t n) {
  const int listener = checked(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0), "socket");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{listener};
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  checked(::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), "bind");
  socklen_t len = sizeof addr;
  checked(::getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len), "getsockname");
  checked(::listen(listener, 1024), "listen");
  pairs.v.resize(n);
  const int one = 1;
  for (Pair& p : pairs.v) {
    p.client = checked(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0), "socket");
    checked(::connect(p.client, reinterpret_cast<sockaddr*>(&addr), sizeof addr), "connect");
    p.server = checked(::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC), "accept");
    ::setsockopt(p.server, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    ::setsockopt(p.client, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
  }
}

}  // namespace

std::vector<std::int64_t> FloorResult::all() const {
  std::vector<std::int64_t> out;
  for (const auto& v : per_connection) out.insert(out.end(), v.begin(), v.end());
  return out;
}

FloorResult run_floor(const FloorRun& run) {
  const std::size_t n = run.connections;
  const std::size_t size = std::max<std::size_t>(run.message_bytes, sizeof(std::int64_t));
  Pairs pairs;
  connect_pairs(pairs, n);

  std::atomic<bool> stop{false};
  const std::int64_t window_start =
      realtime_ns() + static_cast<std::int64_t>(run.warmup_s * 1e9);
  // Receiver thread r reads connections r, r + R, ... (R receiver threads), each from its epoll.
  const std::size_t receivers = std::clamp<std::size_t>(run.receiver_threads, 1, n);
  std::vector<int> epolls;
  struct EpollCloser {
    std::vector<int>& fds;
    ~EpollCloser() {
      for (int fd : fds) ::close(fd);
    }
  } epoll_closer{epolls};
  for (std::size_t r = 0; r < receivers; ++r) {
    epolls.push_back(checked(::epoll_create1(EPOLL_CLOEXEC), "epoll"));
    for (std::size_t i = r; i < n; i += receivers) {
      epoll_event ev{};
      ev.events = EPOLLIN;
      ev.data.u64 = i;
      checked(::epoll_ctl(epolls.back(), EPOLL_CTL_ADD, pairs.v[i].client, &ev), "epoll_ctl");
    }
  }
  std::vector<std::jthread> receiver_threads;
  for (std::size_t r = 0; r < receivers; ++r) {
    receiver_threads.emplace_back([&, ep = epolls[r]] {
      std::array<epoll_event, 64> events{};
      std::vector<char> buf(65536);
      while (!stop.load(std::memory_order_relaxed)) {
        const int k = ::epoll_wait(ep, events.data(), static_cast<int>(events.size()), 100);
        for (int e = 0; e < k; ++e) {
          Pair& p = pairs.v[events[static_cast<std::size_t>(e)].data.u64];
          const TimestampedRead got = recv_timestamped(p.client, buf.data(), buf.size(), MSG_DONTWAIT);
          if (got.bytes <= 0) continue;
          const std::int64_t arrival = got.kernel_ns != 0 ? got.kernel_ns : got.read_ns;
          p.pending.append(buf.data(), static_cast<std::size_t>(got.bytes));
          while (p.pending.size() >= size) {
            std::int64_t sent = 0;
            std::memcpy(&sent, p.pending.data(), sizeof sent);
            if (sent >= window_start) p.ns.push_back(arrival - sent);
            p.pending.erase(0, size);
          }
        }
      }
    });
  }

  // Sender threads: thread 0 is the ticking one; the others wait on the barrier for each tick's
  // start, send their share, and meet again when every share is sent.
  std::atomic<std::int64_t> tick_ns{0};
  const std::size_t threads = std::clamp<std::size_t>(run.sender_threads, 1, n);
  std::barrier tick(static_cast<std::ptrdiff_t>(threads));
  const auto send_share = [&](std::size_t t, std::vector<char>& m) {
    for (std::size_t i = t; i < n; i += threads) {
      const std::int64_t t0 = tick_ns.load();
      std::memcpy(m.data(), &t0, sizeof t0);
      (void)::send(pairs.v[i].server, m.data(), m.size(), MSG_NOSIGNAL);
    }
  };
  std::vector<std::jthread> helpers;
  std::atomic<bool> done{false};
  for (std::size_t t = 1; t < threads; ++t) {
    helpers.emplace_back([&, t] {
      std::vector<char> m(size, 'x');
      for (;;) {
        tick.arrive_and_wait();  // the tick starts
        if (done.load()) return;
        send_share(t, m);
        tick.arrive_and_wait();  // every share sent
      }
    });
  }
  std::vector<char> message(size, 'x');
  const auto period = std::chrono::duration<double>(1.0 / run.rate_hz);
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration<double>(run.seconds + run.warmup_s);
  for (std::size_t k = 1;; ++k) {
    const auto due =
        start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period * static_cast<double>(k));
    if (due > end) break;
    std::this_thread::sleep_until(due);
    tick_ns = realtime_ns();
    if (threads > 1) tick.arrive_and_wait();
    send_share(0, message);
    if (threads > 1) tick.arrive_and_wait();
  }
  done = true;  // the helpers are all waiting for the next tick's start
  if (threads > 1) tick.arrive_and_wait();
  helpers.clear();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  stop = true;
  receiver_threads.clear();

  FloorResult result;
  result.sender_threads = threads;
  for (Pair& p : pairs.v) result.per_connection.push_back(std::move(p.ns));
  return result;
}

}  // namespace legik::bench
