// The floor under bench_latency: what fanning one ~1.1 KB message out to N loopback TCP
// connections costs on this machine with no server around it. A sender writes the message to
// every connection in turn (one send() each, as legikd does, or split over --sender-threads
// threads woken per tick), at --rate Hz; one receiver thread reads every connection from epoll and
// takes the kernel's receive timestamp (SO_TIMESTAMPNS) of each message. Prints, per N, the
// arrival − tick-start p50/p99/max over every message and each connection's own p50 (sorted): its
// step is the serial cost per connection.
//
// Run: build/release/tests/bench/bench_loopback [--clients 1,16,64] [--rate 360] [--seconds 5]
//                                               [--sender-threads 1]
// Loopback only (127.0.0.1, an ephemeral port); bounded by --seconds per client count.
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
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "tests/bench/timestamped_recv.hpp"

namespace {

using legik::bench::realtime_ns;
using legik::bench::recv_timestamped;
using legik::bench::TimestampedRead;

constexpr std::size_t kMessage = 1100;  // about one default legikd frame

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

double quantile(std::vector<std::int64_t> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return static_cast<double>(v[std::min(i, v.size() - 1)]) / 1000.0;
}

void run(std::size_t n, double rate, double seconds, std::size_t sender_threads) {
  const int listener = checked(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0), "socket");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  checked(::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), "bind");
  socklen_t len = sizeof addr;
  checked(::getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len), "getsockname");
  checked(::listen(listener, 1024), "listen");
  std::vector<Pair> pairs(n);
  const int one = 1;
  for (Pair& p : pairs) {
    p.client = checked(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0), "socket");
    checked(::connect(p.client, reinterpret_cast<sockaddr*>(&addr), sizeof addr), "connect");
    p.server = checked(::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC), "accept");
    ::setsockopt(p.server, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    ::setsockopt(p.client, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
  }
  ::close(listener);

  std::atomic<bool> stop{false};
  const std::int64_t window_start = realtime_ns() + 500'000'000;  // 0.5 s warm-up
  std::thread receiver([&] {
    const int ep = checked(::epoll_create1(EPOLL_CLOEXEC), "epoll");
    for (std::size_t i = 0; i < n; ++i) {
      epoll_event ev{};
      ev.events = EPOLLIN;
      ev.data.u64 = i;
      checked(::epoll_ctl(ep, EPOLL_CTL_ADD, pairs[i].client, &ev), "epoll_ctl");
    }
    std::array<epoll_event, 64> events{};
    std::array<char, 65536> buf{};
    while (!stop.load(std::memory_order_relaxed)) {
      const int k = ::epoll_wait(ep, events.data(), static_cast<int>(events.size()), 100);
      for (int e = 0; e < k; ++e) {
        Pair& p = pairs[events[static_cast<std::size_t>(e)].data.u64];
        const TimestampedRead r = recv_timestamped(p.client, buf.data(), buf.size(), MSG_DONTWAIT);
        if (r.bytes <= 0) continue;
        const std::int64_t arrival = r.kernel_ns != 0 ? r.kernel_ns : r.read_ns;
        p.pending.append(buf.data(), static_cast<std::size_t>(r.bytes));
        while (p.pending.size() >= kMessage) {
          std::int64_t sent = 0;
          std::memcpy(&sent, p.pending.data(), sizeof sent);
          if (sent >= window_start) p.ns.push_back(arrival - sent);
          p.pending.erase(0, kMessage);
        }
      }
    }
    ::close(ep);
  });

  // Sender threads: thread 0 is the ticking one; the others wait on the barrier for each tick's
  // start, send their share, and meet again when every share is sent.
  std::atomic<std::int64_t> tick_ns{0};
  const std::size_t threads = std::clamp<std::size_t>(sender_threads, 1, n);
  std::barrier tick(static_cast<std::ptrdiff_t>(threads));
  const auto send_share = [&](std::size_t t) {
    for (std::size_t i = t; i < n; i += threads) {
      std::array<char, kMessage> m{};
      const std::int64_t t0 = tick_ns.load();
      std::memcpy(m.data(), &t0, sizeof t0);
      (void)::send(pairs[i].server, m.data(), m.size(), MSG_NOSIGNAL);
    }
  };
  std::vector<std::jthread> helpers;
  std::atomic<bool> done{false};
  for (std::size_t t = 1; t < threads; ++t) {
    helpers.emplace_back([&, t] {
      for (;;) {
        tick.arrive_and_wait();  // the tick starts
        if (done.load()) return;
        send_share(t);
        tick.arrive_and_wait();  // every share sent
      }
    });
  }
  const auto period = std::chrono::duration<double>(1.0 / rate);
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration<double>(seconds + 0.5);
  for (std::size_t k = 1;; ++k) {
    const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period * static_cast<double>(k));
    if (due > end) break;
    std::this_thread::sleep_until(due);
    tick_ns = realtime_ns();
    if (threads > 1) tick.arrive_and_wait();
    send_share(0);
    if (threads > 1) tick.arrive_and_wait();
  }
  done = true;  // the helpers are all waiting for the next tick's start
  if (threads > 1) tick.arrive_and_wait();
  helpers.clear();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  stop = true;
  receiver.join();

  std::vector<std::int64_t> all;
  std::vector<double> each;
  for (Pair& p : pairs) {
    all.insert(all.end(), p.ns.begin(), p.ns.end());
    each.push_back(quantile(p.ns, 0.5));
    ::close(p.server);
    ::close(p.client);
  }
  std::sort(each.begin(), each.end());
  std::printf("| %zu | %zu | %.0f | %zu | %.0f / %.0f / %.0f |", n, threads, rate, all.size() / n,
              quantile(all, 0.5), quantile(all, 0.99), quantile(all, 1.0));
  for (const double v : each) std::printf(" %.0f", v);
  std::printf(" |\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"bench_loopback: fan-out of one message to N loopback TCP connections"};
  std::vector<std::size_t> clients{1, 16, 64};
  double rate = 360.0, seconds = 5.0;
  std::size_t sender_threads = 1;
  cli.add_option("--clients", clients, "connection counts")->delimiter(',')->capture_default_str();
  cli.add_option("--rate", rate, "messages per second to each connection")->check(CLI::Range(1.0, 5000.0))->capture_default_str();
  cli.add_option("--seconds", seconds, "measured seconds per count")->check(CLI::Range(0.5, 60.0))->capture_default_str();
  cli.add_option("--sender-threads", sender_threads, "threads that share the sends")->check(CLI::Range(1, 64))->capture_default_str();
  CLI11_PARSE(cli, argc, argv);
  try {
    std::printf("| connections | sender threads | rate Hz | messages/connection | tick→arrival µs p50 / p99 / max | each connection's p50 µs (sorted) |\n|---|---|---|---|---|---|\n");
    for (const std::size_t n : clients) {
      if (n < 1 || n > 1024) throw std::runtime_error("--clients must be in [1, 1024]");
      run(n, rate, seconds, sender_threads);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_loopback: %s\n", e.what());
    return 2;
  }
  return 0;
}
