// The floor under bench_latency (loopback_floor.hpp): what fanning one message out to N loopback
// TCP connections costs on this machine with no server around it. Prints, per N, the arrival −
// tick-start p50/p99/max over every message and each connection's own p50 (sorted): its step is
// the serial cost per connection. bench_latency --with-floor runs the same code in its own run.
//
// Run: build/release/tests/bench/bench_loopback [--clients 1,16,64] [--rate 360] [--seconds 5]
//                                               [--sender-threads 1] [--receiver-threads 1]
//                                               [--message-bytes 1100]
// Loopback only (127.0.0.1, an ephemeral port); bounded by --seconds per client count.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <vector>

#include <CLI/CLI.hpp>

#include "tests/bench/loopback_floor.hpp"
#include "tests/bench/percentile.hpp"

namespace {

//! A nearest-rank percentile of nanosecond samples, in µs.
double quantile(const std::vector<std::int64_t>& ns, double q) { return legik::bench::percentile(ns, q) / 1000.0; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"bench_loopback: fan-out of one message to N loopback TCP connections"};
  std::vector<std::size_t> clients{1, 16, 64};
  legik::bench::FloorRun run;
  cli.add_option("--clients", clients, "connection counts")->delimiter(',')->capture_default_str();
  cli.add_option("--rate", run.rate_hz, "messages per second to each connection")->check(CLI::Range(1.0, 5000.0))->capture_default_str();
  cli.add_option("--seconds", run.seconds, "measured seconds per count")->check(CLI::Range(0.5, 60.0))->capture_default_str();
  cli.add_option("--sender-threads", run.sender_threads, "threads that share the sends")->check(CLI::Range(1, 64))->capture_default_str();
  cli.add_option("--receiver-threads", run.receiver_threads, "threads that share the reads (epoll each)")
      ->check(CLI::Range(1, 1024))->capture_default_str();
  cli.add_option("--message-bytes", run.message_bytes, "bytes of the message")->check(CLI::Range(8, 1 << 20))->capture_default_str();
  CLI11_PARSE(cli, argc, argv);
  try {
    std::printf("| connections | sender threads | rate Hz | messages/connection | tick→arrival µs p50 / p99 / max | each connection's p50 µs (sorted) |\n|---|---|---|---|---|---|\n");
    for (const std::size_t n : clients) {
      if (n < 1 || n > 1024) throw std::runtime_error("--clients must be in [1, 1024]");
      run.connections = n;
      const legik::bench::FloorResult r = legik::bench::run_floor(run);
      const std::vector<std::int64_t> all = r.all();
      std::vector<double> each;
      for (const auto& v : r.per_connection) each.push_back(quantile(v, 0.5));
      std::sort(each.begin(), each.end());
      std::printf("| %zu | %zu | %.0f | %zu | %.0f / %.0f / %.0f |", n, r.sender_threads, run.rate_hz, all.size() / n,
                  quantile(all, 0.5), quantile(all, 0.99), quantile(all, 1.0));
      for (const double v : each) std::printf(" %.0f", v);
      std::printf(" |\n");
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_loopback: %s\n", e.what());
    return 2;
  }
  return 0;
}
