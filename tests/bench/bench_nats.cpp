// Through-NATS added latency on one host (issue 17): starts nats-server (127.0.0.1, a free port)
// and legikd (the synthetic walk at --rate, `--nats` to that broker), then for each subscriber
// count N measures, one after the other against the same legikd and broker:
//   direct  N WebSocket clients of legikd's /stream (bench_latency's clients)
//   broker  N NATS subscribers of <prefix>.frame (the NATS text protocol, the same epoll loops)
//   floor   N NATS subscribers of a bare publisher (a thread of this bench writing PUB on a raw
//           socket at the same rate, messages of legikd's mean frame size, stamped just before
//           the write): the broker path with no legikd in it
// Each frame is timed from its own t.pub_ns (legikd hands the frame to its publishers; the bare
// publisher's write) to the kernel receive timestamp of the subscriber's socket. "added" is
// broker minus direct; "legikd's share" is broker minus floor (legikd's hand-off to its NATS
// thread and libnats). The last column says whether the broker path's p99 is over one frame
// period (1 / rate): the sweep's first such N is the subscriber count at which NATS stops
// keeping up within a frame.
// Bounded: about 3 × (warmup + seconds + 1) per N; stops both children by itself.
//
// Run: build/release/tests/bench/bench_nats [--subscribers 1,2,4,8,16,32,64] [--rate 120]
//                                           [--seconds 5] [--warmup 1] [--client-threads 1]
//                                           [--legikd PATH] [--nats-server PATH] [--json]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "tests/bench/latency_client.hpp"
#include "tests/bench/legikd_process.hpp"
#include "tests/bench/percentile.hpp"
#include "tests/bench/timestamped_recv.hpp"

namespace {

using legik::bench::ClientRecord;

struct Options {
  std::string legikd = LEGIK_LEGIKD_PATH;
  std::string nats_server = "nats-server";
  std::vector<std::size_t> subscribers{1, 2, 4, 8, 16, 32, 64};
  double rate = 120.0;
  double seconds = 5.0;
  double warmup = 1.0;
  std::size_t client_threads = 1;  // 0: one per client
  bool json = false;
};

unsigned short free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof addr;
  const bool ok = fd >= 0 && ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0;
  if (fd >= 0) ::close(fd);
  if (!ok) throw std::runtime_error("no free loopback port");
  return ntohs(addr.sin_port);
}

//! A blocking TCP connection to 127.0.0.1:port, or -1.
int connect_loopback(unsigned short port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd >= 0 && ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) return fd;
  if (fd >= 0) ::close(fd);
  return -1;
}

bool can_connect(unsigned short port) {
  const int fd = connect_loopback(port);
  if (fd >= 0) ::close(fd);
  return fd >= 0;
}

//! The floor of the broker path: PUB on a raw socket at `rate`, each message a frame-shaped JSON
//! (what the clients parse: op, seq, source_frame, rx_ns = pub_ns = the time just before the
//! write) padded to `bytes`. Runs on its own thread until destroyed.
class BarePublisher {
 public:
  BarePublisher(unsigned short port, std::string subject, double rate, std::size_t bytes)
      : fd_(connect_loopback(port)), subject_(std::move(subject)), rate_(rate), bytes_(bytes) {
    if (fd_ < 0) throw std::runtime_error("bare publisher: cannot connect to the broker");
    const int one = 1;  // as libnats does: no Nagle delay behind the broker's delayed ACKs
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    char info[4096];
    if (::recv(fd_, info, sizeof info, 0) <= 0 || std::string_view(info, 5) != "INFO ") {
      throw std::runtime_error("bare publisher: no INFO from the broker");
    }
    const std::string_view hello = "CONNECT {\"verbose\":false,\"pedantic\":false,\"name\":\"bench_nats floor\"}\r\n";
    if (::send(fd_, hello.data(), hello.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(hello.size())) {
      throw std::runtime_error("bare publisher: CONNECT failed");
    }
    thread_ = std::thread([this] { run(); });
  }
  ~BarePublisher() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    ::close(fd_);
  }
  BarePublisher(const BarePublisher&) = delete;
  BarePublisher& operator=(const BarePublisher&) = delete;

 private:
  void run() {
    const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate_));
    auto next = std::chrono::steady_clock::now();
    std::string message;
    for (std::uint64_t seq = 1; !stop_.load(); ++seq) {
      next += period;
      std::this_thread::sleep_until(next);
      const std::int64_t now = legik::bench::realtime_ns();
      std::string payload = fmt::format(R"({{"op":"frame","seq":{},"source_frame":{},"t":{{"rx_ns":{},"pub_ns":{}}},"pad":")",
                                        seq, seq, now, now);
      payload.append(bytes_ > payload.size() + 2 ? bytes_ - payload.size() - 2 : 0, 'x');
      payload += "\"}";
      message = fmt::format("PUB {} {}\r\n", subject_, payload.size());
      message += payload;
      message += "\r\n";
      if (::send(fd_, message.data(), message.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(message.size())) return;
    }
  }

  int fd_;
  std::string subject_;
  double rate_;
  std::size_t bytes_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

//! nats-server as a child process on 127.0.0.1:port; SIGTERM (then SIGKILL after 3 s) when done.
class Broker {
 public:
  Broker(const std::string& exe, unsigned short port) : port_(port) {
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int null = ::open("/dev/null", O_WRONLY);
      if (null >= 0) {
        ::dup2(null, STDOUT_FILENO);
        ::dup2(null, STDERR_FILENO);
      }
      const std::string p = std::to_string(port);
      ::execlp(exe.c_str(), exe.c_str(), "-a", "127.0.0.1", "-p", p.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!can_connect(port_)) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error(fmt::format("{} exited before listening on 127.0.0.1:{} (is it installed? "
                                             "tools/setup.sh --test installs nats-server)", exe, port_));
      }
      if (std::chrono::steady_clock::now() > give_up) {
        stop();
        throw std::runtime_error(fmt::format("{} did not listen on 127.0.0.1:{} within 10 s", exe, port_));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  ~Broker() { stop(); }
  Broker(const Broker&) = delete;
  Broker& operator=(const Broker&) = delete;

  [[nodiscard]] unsigned short port() const noexcept { return port_; }
  [[nodiscard]] std::string url() const { return fmt::format("nats://127.0.0.1:{}", port_); }

 private:
  void stop() noexcept {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 300; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

  pid_t pid_ = -1;
  unsigned short port_;
};

struct Quantiles {
  double p50 = 0.0, p99 = 0.0, max = 0.0;  // microseconds
};

struct PathFigures {
  Quantiles latency;        //!< pub_ns -> arrival
  std::uint64_t frames = 0; //!< frames received over all clients
  std::uint64_t lost = 0;   //!< seq gaps over all clients
  std::size_t failed = 0;   //!< clients that failed
  std::uint64_t mean_bytes = 0;  //!< mean message size
};

PathFigures figures(const std::vector<ClientRecord>& records, const char* path) {
  PathFigures f;
  std::vector<double> us;
  std::uint64_t bytes = 0;
  for (const auto& r : records) {
    f.frames += r.frames;
    bytes += r.bytes;
    f.lost += r.seq_gaps;
    if (!r.error.empty()) {
      ++f.failed;
      std::fprintf(stderr, "bench_nats: %s client: %s\n", path, r.error.c_str());
    }
    for (const std::int64_t ns : r.client_ns) us.push_back(static_cast<double>(ns) / 1000.0);
  }
  f.mean_bytes = f.frames == 0 ? 0 : bytes / f.frames;
  f.latency = {legik::bench::percentile(us, 0.50), legik::bench::percentile(us, 0.99),
               us.empty() ? 0.0 : *std::max_element(us.begin(), us.end())};
  return f;
}

struct Cell {
  std::size_t subscribers = 0;
  PathFigures direct, broker, floor;
};

//! n clients of the server at `port`: legikd's WebSocket (no subject) or the broker's subscribers.
PathFigures measure(const Options& o, unsigned short port, std::size_t n, const std::string& nats_subject) {
  legik::bench::ClientRun run;
  run.host = "127.0.0.1";
  run.port = port;
  run.clients = n;
  run.threads = o.client_threads == 0 ? n : o.client_threads;
  run.warmup = std::chrono::milliseconds(static_cast<long>(o.warmup * 1000.0));
  run.measure = std::chrono::milliseconds(static_cast<long>(o.seconds * 1000.0));
  run.nats_subject = nats_subject;
  return figures(legik::bench::run_clients(run, nullptr), nats_subject.empty() ? "WebSocket" : "NATS");
}

std::string cell(const Quantiles& q) { return fmt::format("{:.0f} / {:.0f} / {:.0f}", q.p50, q.p99, q.max); }

void print_json(const Options& o, const std::vector<Cell>& cells, FILE* out) {
  const auto q = [](const PathFigures& f) {
    return fmt::format("{{\"p50_us\":{:.1f},\"p99_us\":{:.1f},\"max_us\":{:.1f},\"frames\":{},\"lost\":{}}}",
                       f.latency.p50, f.latency.p99, f.latency.max, f.frames, f.lost);
  };
  std::string s = fmt::format("{{\"rate_hz\":{},\"frame_period_us\":{:.1f},\"cells\":[", o.rate, 1e6 / o.rate);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Cell& c = cells[i];
    s += fmt::format("{}{{\"subscribers\":{},\"websocket\":{},\"nats\":{},\"nats_floor\":{},\"added_p50_us\":{:.1f},"
                     "\"added_p99_us\":{:.1f},\"ratio_to_floor_p50\":{:.3f},\"ratio_to_floor_p99\":{:.3f}}}",
                     i ? "," : "", c.subscribers, q(c.direct), q(c.broker), q(c.floor),
                     c.broker.latency.p50 - c.direct.latency.p50, c.broker.latency.p99 - c.direct.latency.p99,
                     c.broker.latency.p50 / std::max(1.0, c.floor.latency.p50),
                     c.broker.latency.p99 / std::max(1.0, c.floor.latency.p99));
  }
  s += "]}\n";
  std::fputs(s.c_str(), out);
  std::fflush(out);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"bench_nats: legikd's frames through a local nats-server against the direct WebSocket path"};
  Options o;
  cli.add_option("--legikd", o.legikd, "the legikd executable")->capture_default_str();
  cli.add_option("--nats-server", o.nats_server, "the nats-server executable (PATH is searched)")->capture_default_str();
  cli.add_option("--subscribers", o.subscribers, "subscriber counts (each measured on both paths)")
      ->delimiter(',')->capture_default_str();
  cli.add_option("--rate", o.rate, "source rate in Hz")->check(CLI::Range(1.0, 10000.0))->capture_default_str();
  cli.add_option("--seconds", o.seconds, "measured seconds per path and count")->check(CLI::Range(0.5, 60.0))->capture_default_str();
  cli.add_option("--warmup", o.warmup, "unmeasured seconds after connecting")->check(CLI::Range(0.0, 10.0))->capture_default_str();
  cli.add_option("--client-threads", o.client_threads, "client threads (0: one per client)")->capture_default_str();
  cli.add_flag("--json", o.json, "print {\"cells\":[...]} on stdout (the table goes to stderr)");
  try {
    cli.parse(argc, argv);
    for (const std::size_t n : o.subscribers) {
      if (n < 1 || n > 1024) throw CLI::ValidationError("--subscribers", fmt::format("{} is not in [1, 1024]", n));
    }
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }
  FILE* json_out = o.json ? ::fdopen(::dup(STDOUT_FILENO), "w") : stdout;
  try {
    if (o.json && ::dup2(STDERR_FILENO, STDOUT_FILENO) < 0) throw std::runtime_error("dup2 failed");
    Broker broker(o.nats_server, free_port());
    legik::bench::LegikdProcess server(o.legikd, o.rate, {"--nats", broker.url()});
    const double period_us = 1e6 / o.rate;
    // The default prefix is legik.<host>.<session>: three tokens.
    const std::string subject = "legik.*.*.frame";
    std::printf("%.0f Hz (frame period %.0f µs), %.1f s per path and count; pub_ns → kernel arrival, µs\n\n",
                o.rate, period_us, o.seconds);
    std::printf("| subscribers | WebSocket p50 / p99 / max | NATS p50 / p99 / max | added p50 / p99 | "
                "bare publisher via NATS p50 / p99 / max | NATS / bare p50 / p99 | NATS p99 over a frame period | "
                "lost (WebSocket / NATS / bare) |\n|---|---|---|---|---|---|---|---|\n");
    std::fflush(stdout);
    std::vector<Cell> cells;
    std::optional<std::size_t> first_over;
    for (const std::size_t n : o.subscribers) {
      Cell c{n, measure(o, server.port(), n, ""), measure(o, broker.port(), n, subject), {}};
      {
        const std::string floor_subject = "bench.floor.frame";
        BarePublisher bare(broker.port(), floor_subject, o.rate,
                           c.broker.mean_bytes == 0 ? 1024 : static_cast<std::size_t>(c.broker.mean_bytes));
        c.floor = measure(o, broker.port(), n, floor_subject);
      }
      const bool over = c.broker.latency.p99 > period_us;
      if (over && !first_over) first_over = n;
      std::printf("| %zu | %s | %s | %+.0f / %+.0f | %s | %.2f / %.2f | %s | %llu / %llu / %llu |\n", n,
                  cell(c.direct.latency).c_str(), cell(c.broker.latency).c_str(),
                  c.broker.latency.p50 - c.direct.latency.p50, c.broker.latency.p99 - c.direct.latency.p99,
                  cell(c.floor.latency).c_str(), c.broker.latency.p50 / std::max(1.0, c.floor.latency.p50),
                  c.broker.latency.p99 / std::max(1.0, c.floor.latency.p99), over ? "**yes**" : "no",
                  static_cast<unsigned long long>(c.direct.lost), static_cast<unsigned long long>(c.broker.lost),
                  static_cast<unsigned long long>(c.floor.lost));
      std::fflush(stdout);
      if (c.direct.frames == 0 || c.broker.frames == 0 || c.floor.frames == 0) {
        throw std::runtime_error(fmt::format("{} subscribers: no frame arrived on the {} path", n,
                                             c.direct.frames == 0 ? "WebSocket" : c.broker.frames == 0 ? "NATS" : "bare NATS"));
      }
      cells.push_back(c);
    }
    std::printf("\n%s\n", first_over ? fmt::format("NATS p99 first exceeds one frame period at {} subscribers", *first_over).c_str()
                                     : "NATS p99 stays within one frame period at every count measured");
    if (o.json) print_json(o, cells, json_out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_nats: %s\n", e.what());
    return 2;
  }
  return 0;
}
