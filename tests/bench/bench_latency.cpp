// Added latency of legikd on loopback: for each source rate, starts legikd serving the synthetic
// walk at that rate, then for each client count connects that many WebSocket clients, warms up
// and measures. Prints one Markdown row per (rate, clients) cell:
//   server  pub_ns - rx_ns   (solve + publish stage, from the frame's own timestamps)
//   client  arrival - pub_ns (serialization, queue, socket write, loopback), arrival being the
//           kernel receive timestamp of the client's socket
//   total   arrival - rx_ns
//   read    read - rx_ns: total plus the client thread's own wake-up (CLOCK_REALTIME after recvmsg)
//   first send  legikd's rx -> the first WebSocket send of each frame issued (its /metrics histogram
//           legik_first_send_seconds, read around each slice: quantiles interpolated inside the
//           1-1.5-2-3-5-7 buckets, the share at or under 30 us exact)
// p50/p99/max over every frame of every client, frames lost to seq gaps (per client; the worst
// client shown), source frames the server skipped, legikd's CPU share and its memory from /proc.
// Bounded: about (warmup + seconds + 1) per cell; stops by itself.
//
// Run: build/release/tests/bench/bench_latency [--rates 120,360,1000] [--clients 1,16,64]
//                                              [--seconds 5] [--warmup 1] [--legikd PATH] [--per-client]
//                                              [--client-threads 1 (0: one per client)]
//                                              [--legikd-arg=ARG ...] [--natnet-connect PORT]
//                                              [--with-floor [--rounds 4]] [--json]
// --with-floor also measures the platform floor (loopback_floor.hpp: a bare sender, the same
// clients, rate, message size and client threads) in slices alternating with legikd's, and
// prints legikd's rx→arrival as a ratio to the floor's tick→arrival.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <exception>
#include <string>
#include <vector>
#include <unistd.h>
#include <stdexcept>
#include <optional>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "tests/bench/latency_client.hpp"
#include "tests/bench/legikd_process.hpp"
#include "tests/bench/loopback_floor.hpp"

namespace {

using legik::bench::ClientRecord;

struct Options {
  std::string legikd = LEGIK_LEGIKD_PATH;
  std::vector<double> rates{120.0, 360.0, 1000.0};
  std::vector<std::size_t> clients{1, 16, 64};
  double seconds = 5.0;
  double warmup = 1.0;
  bool per_client = false;
  std::size_t client_threads = 1;  // 0: one per client
  std::vector<std::string> legikd_args;  // "{sink}" is replaced by the UDP sink's port
  bool with_floor = false;               // run bench_loopback's bare sender per cell, print the ratio
  bool json = false;                     // {"cells":[...]} on stdout (the table goes to stderr)
  std::size_t rounds = 4;                // --with-floor: alternating legikd / floor slices per cell
  unsigned short natnet_connect = 0;     // legikd's NatNet server command port, 0 = none
};

//! The extra legikd arguments with "{sink}" replaced by the sink's port.
std::vector<std::string> with_sink(std::vector<std::string> args, unsigned short sink_port) {
  for (std::string& a : args) {
    for (auto at = a.find("{sink}"); at != std::string::npos; at = a.find("{sink}")) {
      a.replace(at, 6, std::to_string(sink_port));
    }
  }
  return args;
}

struct Quantiles {
  double p50 = 0.0, p99 = 0.0, max = 0.0;  // microseconds
};

Quantiles quantiles(std::vector<std::int64_t>& ns) {
  if (ns.empty()) return {};
  std::sort(ns.begin(), ns.end());
  const auto at = [&ns](double q) {
    const auto i = static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1) + 0.5);
    return static_cast<double>(ns[std::min(i, ns.size() - 1)]) / 1000.0;
  };
  return {at(0.50), at(0.99), static_cast<double>(ns.back()) / 1000.0};
}

std::vector<std::int64_t> merged(const std::vector<ClientRecord>& records,
                                 std::vector<std::int64_t> ClientRecord::*field) {
  std::vector<std::int64_t> out;
  for (const auto& r : records) out.insert(out.end(), (r.*field).begin(), (r.*field).end());
  return out;
}

std::string cell(const Quantiles& q) { return fmt::format("{:.0f} / {:.0f} / {:.0f}", q.p50, q.p99, q.max); }

void print_header() {
  std::printf("| rate Hz | clients | frames/client | server rx→pub µs p50/p99/max | client pub→arrival µs "
              "p50/p99/max | **total rx→arrival** µs p50/p99/max | rx→read by the client µs p50/p99/max | "
              "lost (sum / worst client) | server skipped | CPU legikd / clients | legikd RSS / HWM MB | "
              "rx→first send µs p50/p99 (share ≤ 30 µs) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
}

//! legikd's own rx -> first WebSocket send issued (its legik_first_send_seconds histogram, read from
//! /metrics around each measured slice): bucket-interpolated quantiles, the share at <= 30 us exact.
struct FirstSend {
  double p50 = 0.0, p99 = 0.0, share_30 = 0.0;
  double frames = 0.0;
};

struct CellFigures {
  Quantiles server;  //!< rx -> publish in legikd
  Quantiles total;   //!< rx -> arrival at the clients (kernel receive timestamp)
  FirstSend first_send;
};

CellFigures print_row(double rate, std::size_t n, std::vector<ClientRecord>& records,
               const legik::bench::ProcessSample& before, const legik::bench::ProcessSample& after,
               double client_cpu, bool per_client, const FirstSend& first_send) {
  std::uint64_t frames = 0, lost = 0, worst = 0, skipped = 0, untimed = 0;
  std::size_t failed = 0;
  for (const auto& r : records) {
    frames += r.frames;
    lost += r.seq_gaps;
    worst = std::max(worst, r.seq_gaps);
    skipped = std::max(skipped, r.source_gaps);
    untimed += r.no_timestamp;
    if (!r.error.empty()) {
      ++failed;
      std::fprintf(stderr, "bench_latency: client: %s\n", r.error.c_str());
    }
  }
  if (per_client) {
    // Each client's own arrival p50 / p99, sorted by p50: a slope across the clients is the
    // server's serial per-client send cost.
    std::vector<Quantiles> each;
    for (auto& r : records) each.push_back(quantiles(r.total_ns));
    std::sort(each.begin(), each.end(), [](const Quantiles& a, const Quantiles& b) { return a.p50 < b.p50; });
    std::fprintf(stderr, "per-client rx→arrival p50/p99 µs at %.0f Hz, %zu clients:", rate, n);
    for (const auto& q : each) std::fprintf(stderr, " %.0f/%.0f", q.p50, q.p99);
    std::fprintf(stderr, "\n");
  }
  auto server = merged(records, &ClientRecord::server_ns);
  auto client = merged(records, &ClientRecord::client_ns);
  auto total = merged(records, &ClientRecord::total_ns);
  auto read = merged(records, &ClientRecord::read_total_ns);
  if (untimed > 0) {
    std::fprintf(stderr, "bench_latency: %llu frames had no kernel timestamp (their read time was used)\n",
                 static_cast<unsigned long long>(untimed));
  }
  const double cpu = legik::bench::cpu_share(before, after);
  std::printf("| %.0f | %zu%s | %.0f | %s | %s | %s | %s | %llu / %llu | %llu | %.0f %% / %.0f %% | %.1f / %.1f | %s |\n", rate, n,
              failed ? fmt::format(" ({} failed)", failed).c_str() : "",
              static_cast<double>(frames) / static_cast<double>(std::max<std::size_t>(1, n)),
              cell(quantiles(server)).c_str(), cell(quantiles(client)).c_str(),
              cell(quantiles(total)).c_str(), cell(quantiles(read)).c_str(), static_cast<unsigned long long>(lost),
              static_cast<unsigned long long>(worst), static_cast<unsigned long long>(skipped),
              100.0 * cpu, 100.0 * client_cpu, after.rss_kb / 1024.0, after.hwm_kb / 1024.0,
              first_send.frames > 0.0
                  ? fmt::format("{:.1f} / {:.1f} ({:.1f} %)", first_send.p50, first_send.p99, 100.0 * first_send.share_30).c_str()
                  : "-");
  std::fflush(stdout);
  return {quantiles(server), quantiles(total), first_send};
}

//! The wire size of a server's WebSocket text frame carrying `payload` bytes.
std::size_t ws_frame_bytes(double payload) {
  const auto n = static_cast<std::size_t>(payload + 0.5);
  return n + (n < 126 ? 2 : n <= 0xffff ? 4 : 10);
}

struct Cell {
  double rate = 0.0;
  std::size_t clients = 0;
  CellFigures legikd;
  std::optional<Quantiles> floor;
  //! The median over the rounds of each round's p99 ratio (robust to one slice's stall).
  double ratio_p99_rounds_median = 0.0;
};

void run_rate(const Options& o, double rate, std::vector<Cell>& cells) {
  legik::bench::UdpSink sink(o.natnet_connect);
  legik::bench::LegikdProcess server(o.legikd, rate, with_sink(o.legikd_args, sink.port()));
  // With the floor, the cell's seconds are split into o.rounds alternating slices of legikd and
  // of the bare sender, so that both see the same machine (a shared VM drifts within seconds).
  const std::size_t rounds = o.with_floor ? o.rounds : 1;
  const double slice = o.seconds / static_cast<double>(rounds);
  for (const std::size_t n : o.clients) {
    legik::bench::ClientRun run;
    run.host = server.host();
    run.port = server.port();
    run.clients = n;
    run.threads = o.client_threads == 0 ? n : o.client_threads;
    run.warmup = std::chrono::milliseconds(static_cast<long>(o.warmup * 1000.0));
    run.measure = std::chrono::milliseconds(static_cast<long>(slice * 1000.0));
    std::vector<ClientRecord> records;
    std::vector<std::int64_t> floor_ns;
    std::vector<double> round_ratios;  // p99 of legikd's slice / p99 of the floor's, per round
    legik::bench::ProcessSample used, self_used;  // summed over the legikd slices
    legik::bench::HistogramCounts first_send;       // summed over the legikd slices
    for (std::size_t r = 0; r < rounds; ++r) {
      legik::bench::ProcessSample before, self_before;
      legik::bench::HistogramCounts sent_before;
      std::vector<ClientRecord> got = legik::bench::run_clients(run, [&] {
        before = server.sample();
        self_before = legik::bench::self_sample();
        sent_before = legik::bench::parse_histogram(server.http_get("/metrics"), "legik_first_send_seconds");
      });
      const auto after = server.sample();
      const auto self_after = legik::bench::self_sample();
      const auto sent_after = legik::bench::parse_histogram(server.http_get("/metrics"), "legik_first_send_seconds");
      if (first_send.cumulative.empty()) {
        first_send.bounds_us = sent_after.bounds_us;
        first_send.cumulative.assign(sent_after.cumulative.size(), 0.0);
      }
      for (std::size_t i = 0; i < first_send.cumulative.size() && i < sent_after.cumulative.size(); ++i) {
        first_send.cumulative[i] += sent_after.cumulative[i] - (i < sent_before.cumulative.size() ? sent_before.cumulative[i] : 0.0);
      }
      used.wall_s += after.wall_s - before.wall_s;
      used.cpu_s += after.cpu_s - before.cpu_s;
      used.rss_kb = after.rss_kb;
      used.hwm_kb = after.hwm_kb;
      self_used.wall_s += self_after.wall_s - self_before.wall_s;
      self_used.cpu_s += self_after.cpu_s - self_before.cpu_s;
      std::uint64_t bytes = 0, frames = 0;
      for (const auto& c : got) {
        bytes += c.bytes;
        frames += c.frames;
      }
      std::vector<std::int64_t> slice_total;
      for (const auto& c : got) slice_total.insert(slice_total.end(), c.total_ns.begin(), c.total_ns.end());
      records.insert(records.end(), std::make_move_iterator(got.begin()), std::make_move_iterator(got.end()));
      if (!o.with_floor) continue;
      // The same clients, rate, message size (legikd's mean frame on the wire) and client threads.
      legik::bench::FloorRun f;
      f.connections = n;
      f.rate_hz = rate;
      f.seconds = slice;
      f.message_bytes = ws_frame_bytes(frames ? static_cast<double>(bytes) / static_cast<double>(frames) : 1100.0);
      f.receiver_threads = run.threads;
      std::vector<std::int64_t> ns = legik::bench::run_floor(f).all();
      floor_ns.insert(floor_ns.end(), ns.begin(), ns.end());
      round_ratios.push_back(quantiles(slice_total).p99 / std::max(1.0, quantiles(ns).p99));
    }
    FirstSend fs;
    if (!first_send.cumulative.empty()) {
      fs.frames = first_send.cumulative.back();
      fs.p50 = legik::bench::histogram_quantile({}, first_send, 0.50);
      fs.p99 = legik::bench::histogram_quantile({}, first_send, 0.99);
      fs.share_30 = legik::bench::histogram_share_under({}, first_send, 30.0);
    }
    Cell c{rate, n, print_row(rate, n, records, legik::bench::ProcessSample{}, used, cpu_share({}, self_used),
                              o.per_client, fs), std::nullopt};
    if (o.with_floor) {
      c.floor = quantiles(floor_ns);
      std::sort(round_ratios.begin(), round_ratios.end());
      const std::size_t m = round_ratios.size();
      c.ratio_p99_rounds_median = m % 2 ? round_ratios[m / 2] : 0.5 * (round_ratios[m / 2 - 1] + round_ratios[m / 2]);
      std::fprintf(stderr, "bench_latency: %.0f Hz, %zu clients: legikd rx→arrival p50/p99 %.0f/%.0f µs, floor "
                   "(the bare sender, %zu slices alternating with legikd's) %.0f/%.0f µs: ratio %.2f / %.2f (p99 ratio, "
                   "median of the rounds' %.2f)\n", rate, n,
                   c.legikd.total.p50, c.legikd.total.p99, rounds, c.floor->p50, c.floor->p99,
                   c.legikd.total.p50 / std::max(1.0, c.floor->p50), c.legikd.total.p99 / std::max(1.0, c.floor->p99),
                   c.ratio_p99_rounds_median);
    }
    cells.push_back(c);
    if (!o.legikd_args.empty() || o.natnet_connect != 0) {
      std::fprintf(stderr, "bench_latency: %.0f Hz, %zu clients: the UDP sink received %llu datagrams, %llu bytes so far\n",
                   rate, n, static_cast<unsigned long long>(sink.datagrams()), static_cast<unsigned long long>(sink.bytes()));
    }
  }
}

}  // namespace

void print_json(const std::vector<Cell>& cells, FILE* out) {
  const auto q = [](const Quantiles& x) { return fmt::format("{{\"p50_us\":{:.1f},\"p99_us\":{:.1f},\"max_us\":{:.1f}}}", x.p50, x.p99, x.max); };
  std::string s = "{\"cells\":[";
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Cell& c = cells[i];
    s += fmt::format("{}{{\"clients\":{},\"rate_hz\":{},\"legikd\":{},\"rx_to_publish\":{}", i ? "," : "", c.clients,
                     c.rate, q(c.legikd.total), q(c.legikd.server));
    const FirstSend& fs = c.legikd.first_send;
    if (fs.frames > 0.0) {
      s += fmt::format(",\"rx_to_first_send\":{{\"p50_us\":{:.1f},\"p99_us\":{:.1f},\"share_le_30us\":{:.4f},\"frames\":{:.0f}}}",
                       fs.p50, fs.p99, fs.share_30, fs.frames);
    }
    if (c.floor) {
      s += fmt::format(",\"floor\":{},\"ratio_p50\":{:.3f},\"ratio_p99\":{:.3f},\"ratio_p99_rounds_median\":{:.3f}",
                       q(*c.floor), c.legikd.total.p50 / std::max(1.0, c.floor->p50),
                       c.legikd.total.p99 / std::max(1.0, c.floor->p99), c.ratio_p99_rounds_median);
    }
    s += "}";
  }
  s += "]}\n";
  std::fputs(s.c_str(), out);
  std::fflush(out);
}

int main(int argc, char** argv) {
  CLI::App cli{"bench_latency: legikd's added latency with 1..64 WebSocket clients on loopback"};
  Options o;
  cli.add_option("--legikd", o.legikd, "the legikd executable")->capture_default_str();
  cli.add_option("--rates,--rate", o.rates, "source rates in Hz")->delimiter(',')->capture_default_str();
  cli.add_option("--clients", o.clients, "client counts")->delimiter(',')->capture_default_str();
  cli.add_option("--seconds", o.seconds, "measured seconds per cell")->check(CLI::Range(0.5, 60.0))->capture_default_str();
  cli.add_option("--warmup", o.warmup, "unmeasured seconds per cell after connecting")->check(CLI::Range(0.0, 10.0))->capture_default_str();
  cli.add_option("--client-threads", o.client_threads,
                 "client threads, each an epoll loop over its share of the clients (0: one per client)")
      ->capture_default_str();
  cli.add_flag("--per-client", o.per_client, "print each client's p50/p99 (sorted) to stderr");
  cli.add_flag("--with-floor", o.with_floor,
               "measure bench_loopback's bare sender in each cell too (the same clients, rate, seconds, message size "
               "and client threads, in slices alternating with legikd's) and print legikd's figures as a ratio to it");
  cli.add_option("--rounds", o.rounds, "--with-floor: the alternating slices of each (the cell's seconds split between them)")
      ->check(CLI::Range(1, 20))->capture_default_str();
  cli.add_flag("--json", o.json, "print {\"cells\":[...]} on stdout (the table goes to stderr)");
  cli.add_option("--legikd-arg", o.legikd_args,
                 "an extra legikd argument (repeatable); {sink} is the port of a UDP sink this bench drains, "
                 "e.g. --legikd-arg=--vmc --legikd-arg=127.0.0.1:{sink}")
      ->allow_extra_args(false);
  cli.add_option("--natnet-connect", o.natnet_connect,
                 "legikd's NatNet server command port: the sink connects to it and receives its frames");
  try {
    cli.parse(argc, argv);
    for (const double r : o.rates) {
      if (!(r >= 1.0 && r <= 10000.0)) throw CLI::ValidationError("--rates", fmt::format("{} is not in [1, 10000]", r));
    }
    for (const std::size_t n : o.clients) {
      if (n < 1 || n > 1024) throw CLI::ValidationError("--clients", fmt::format("{} is not in [1, 1024]", n));
    }
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }
  // stdout, kept for the JSON before the table is sent to stderr.
  FILE* json_out = o.json ? ::fdopen(::dup(STDOUT_FILENO), "w") : stdout;
  try {
    // With --json the Markdown table goes to stderr and stdout carries the JSON alone.
    if (o.json && ::dup2(STDERR_FILENO, STDOUT_FILENO) < 0) throw std::runtime_error("dup2 failed");
    print_header();
    std::vector<Cell> cells;
    for (const double r : o.rates) run_rate(o, r, cells);
    if (o.json) print_json(cells, json_out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_latency: %s\n", e.what());
    return 2;
  }
  return 0;
}
