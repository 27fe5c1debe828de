#include "tests/bench/legikd_process.hpp"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

namespace legik::bench {
namespace {

constexpr int kStartTimeoutMs = 60'000;

std::string write_config(double rate_hz) {
  char path[] = "/tmp/bench_latency_XXXXXX";
  const int fd = ::mkstemp(path);
  if (fd < 0) throw std::runtime_error(std::string("cannot create a temporary config: ") + std::strerror(errno));
  const std::string text = fmt::format(
      R"({{"source":{{"kind":"synthetic","loop":true,"synthetic":{{"rate_hz":{},"seconds":10}}}},)"
      R"("outputs":{{"max_clients":1024}},"logging":{{"level":"warn","status_interval_s":0}}}})",
      rate_hz);
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  ::close(fd);
  if (!ok) throw std::runtime_error(std::string("cannot write ") + path);
  return path;
}

// Reads stdout until "legikd listening on HOST:PORT" (or the timeout, or EOF).
std::string read_listen_line(int fd, pid_t pid) {
  std::string text;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kStartTimeoutMs);
  while (std::chrono::steady_clock::now() < deadline) {
    if (const auto nl = text.find('\n'); nl != std::string::npos) {
      const std::string line = text.substr(0, nl);
      if (line.rfind("legikd listening on ", 0) == 0) return line.substr(20);
      text.erase(0, nl + 1);
      continue;
    }
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char buf[512];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  int status = 0;
  if (::waitpid(pid, &status, WNOHANG) == pid) {
    throw std::runtime_error(fmt::format("legikd exited before listening (status {})", status));
  }
  throw std::runtime_error("legikd did not print its listening address within 60 s");
}

}  // namespace

double cpu_share(const ProcessSample& before, const ProcessSample& after) noexcept {
  const double wall = after.wall_s - before.wall_s;
  return wall > 0.0 ? (after.cpu_s - before.cpu_s) / wall : 0.0;
}

ProcessSample self_sample() noexcept {
  ProcessSample s;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  const auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  s.cpu_s = seconds(u.ru_utime) + seconds(u.ru_stime);
  return s;
}

LegikdProcess::LegikdProcess(const std::string& exe, double rate_hz, const std::vector<std::string>& extra_args)
    : config_path_(write_config(rate_hz)) {
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  std::vector<std::string> args = {exe, "--config", config_path_, "--listen", "127.0.0.1:0"};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    ::execv(exe.c_str(), argv.data());
    std::fprintf(stderr, "bench_latency: cannot run %s: %s\n", exe.c_str(), std::strerror(errno));
    std::_Exit(127);
  }
  ::close(pipe_fds[1]);
  stdout_fd_ = pipe_fds[0];
  std::string address;
  try {
    address = read_listen_line(stdout_fd_, pid_);
  } catch (...) {
    shutdown();
    throw;
  }
  const auto colon = address.rfind(':');
  host_ = address.substr(0, colon);
  port_ = static_cast<unsigned short>(std::stoul(address.substr(colon + 1)));
}

LegikdProcess::~LegikdProcess() { shutdown(); }

void LegikdProcess::shutdown() noexcept {
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    int status = 0;
    bool gone = false;
    for (int i = 0; i < 300 && !gone; ++i) {
      gone = ::waitpid(pid_, &status, WNOHANG) == pid_;
      if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!gone) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status, 0);
    }
    pid_ = -1;
  }
  if (stdout_fd_ >= 0) ::close(stdout_fd_);
  stdout_fd_ = -1;
  if (!config_path_.empty()) ::unlink(config_path_.c_str());
  config_path_.clear();
}

ProcessSample LegikdProcess::sample() const {
  ProcessSample s;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  std::ifstream stat(fmt::format("/proc/{}/stat", pid_));
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto close_paren = text.rfind(')');
  if (close_paren != std::string::npos) {
    // After "pid (comm)": state is field 3; utime and stime are fields 14 and 15.
    std::istringstream fields(text.substr(close_paren + 2));
    std::string v;
    double utime = 0.0, stime = 0.0;
    for (int field = 3; field <= 15 && fields >> v; ++field) {
      if (field == 14) utime = std::stod(v);
      if (field == 15) stime = std::stod(v);
    }
    s.cpu_s = (utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }
  std::ifstream status(fmt::format("/proc/{}/status", pid_));
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) s.rss_kb = std::stod(line.substr(6));
    if (line.rfind("VmHWM:", 0) == 0) s.hwm_kb = std::stod(line.substr(6));
  }
  return s;
}

}  // namespace legik::bench

namespace legik::bench {

UdpSink::UdpSink(unsigned short natnet_server_port) : natnet_port_(natnet_server_port) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error("UdpSink: socket failed");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(fd_);
    throw std::runtime_error("UdpSink: bind to 127.0.0.1 failed");
  }
  port_ = ntohs(a.sin_port);
  thread_ = std::thread([this] { run(); });
}

UdpSink::~UdpSink() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  ::close(fd_);
}

void UdpSink::run() {
  sockaddr_in server{};
  server.sin_family = AF_INET;
  server.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  server.sin_port = htons(natnet_port_);
  // NatNet 3.x client messages: CONNECT (id 0) with an sSender (name[256], app version[4],
  // NatNet version[4]), then KEEPALIVE (id 10, empty) so the server keeps streaming to us.
  std::vector<unsigned char> connect(4 + 264, 0);
  connect[0] = 0;
  connect[2] = static_cast<unsigned char>(264 & 0xFF);
  connect[3] = static_cast<unsigned char>(264 >> 8);
  const char name[] = "bench_latency";
  std::memcpy(connect.data() + 4, name, sizeof name);
  connect[4 + 260] = 3;  // NatNet 3.1
  connect[4 + 261] = 1;
  const unsigned char keepalive[4] = {10, 0, 0, 0};
  auto last_keepalive = std::chrono::steady_clock::now() - std::chrono::seconds(2);
  bool connected = false;
  std::vector<unsigned char> buffer(65536);
  while (!stop_) {
    const auto now = std::chrono::steady_clock::now();
    if (natnet_port_ != 0 && now - last_keepalive > std::chrono::seconds(1)) {
      const auto& msg = connected ? std::vector<unsigned char>(keepalive, keepalive + 4) : connect;
      (void)::sendto(fd_, msg.data(), msg.size(), 0, reinterpret_cast<sockaddr*>(&server), sizeof server);
      connected = true;
      last_keepalive = now;
    }
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    for (;;) {
      const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
      if (n < 0) break;
      ++datagrams_;
      bytes_ += static_cast<std::uint64_t>(n);
    }
  }
}

std::string LegikdProcess::http_get(const std::string& path) const {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error("http_get: socket failed");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port_);
  ::inet_pton(AF_INET, host_.c_str(), &a.sin_addr);
  timeval tv{2, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  std::string out;
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) {
    const std::string req = "GET " + path + " HTTP/1.0\r\nHost: " + host_ + "\r\n\r\n";
    if (::send(fd, req.data(), req.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(req.size())) {
      char buf[16384];
      for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) out.append(buf, static_cast<std::size_t>(n));
    }
  }
  ::close(fd);
  const auto body = out.find("\r\n\r\n");
  if (out.rfind("HTTP/1.", 0) != 0 || out.find(" 200 ") > out.find("\r\n") || body == std::string::npos) {
    throw std::runtime_error("http_get " + path + ": no 200 answer from legikd");
  }
  return out.substr(body + 4);
}

HistogramCounts parse_histogram(const std::string& text, const std::string& name) {
  HistogramCounts h;
  const std::string prefix = name + "_bucket{le=\"";
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) != 0) continue;
    const auto close = line.find("\"}", prefix.size());
    if (close == std::string::npos) continue;
    const std::string le = line.substr(prefix.size(), close - prefix.size());
    h.bounds_us.push_back(le == "+Inf" ? std::numeric_limits<double>::infinity() : std::stod(le) * 1e6);
    h.cumulative.push_back(std::stod(line.substr(close + 2)));
  }
  return h;
}

namespace {
//! after - before per bucket (not cumulative); empty when the two do not match.
std::vector<double> bucket_delta(const HistogramCounts& before, const HistogramCounts& after) {
  if (after.cumulative.empty() || (!before.cumulative.empty() && before.cumulative.size() != after.cumulative.size())) {
    return {};
  }
  std::vector<double> d(after.cumulative.size());
  double prev = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double c = after.cumulative[i] - (before.cumulative.empty() ? 0.0 : before.cumulative[i]);
    d[i] = c - prev;
    prev = c;
  }
  return d;
}
}  // namespace

double histogram_quantile(const HistogramCounts& before, const HistogramCounts& after, double q) {
  const std::vector<double> d = bucket_delta(before, after);
  double total = 0.0;
  for (const double x : d) total += x;
  if (!(total > 0.0)) return 0.0;
  const double want = q * total;
  double seen = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (seen + d[i] >= want && d[i] > 0.0) {
      const double lo = i == 0 ? 0.0 : after.bounds_us[i - 1];
      const double hi = std::isinf(after.bounds_us[i]) ? lo : after.bounds_us[i];
      return lo + (hi - lo) * (want - seen) / d[i];
    }
    seen += d[i];
  }
  return after.bounds_us.size() > 1 ? after.bounds_us[after.bounds_us.size() - 2] : 0.0;
}

double histogram_share_under(const HistogramCounts& before, const HistogramCounts& after, double bound_us) {
  const std::vector<double> d = bucket_delta(before, after);
  double total = 0.0, under = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    total += d[i];
    if (after.bounds_us[i] <= bound_us * (1.0 + 1e-9)) under += d[i];
  }
  return total > 0.0 ? under / total : 0.0;
}

}  // namespace legik::bench

