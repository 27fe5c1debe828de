#include "tests/bench/legikd_process.hpp"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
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

LegikdProcess::LegikdProcess(const std::string& exe, double rate_hz) : config_path_(write_config(rate_hz)) {
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  std::vector<std::string> args = {exe, "--config", config_path_, "--listen", "127.0.0.1:0"};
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
