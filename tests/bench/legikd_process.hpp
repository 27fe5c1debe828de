#pragma once

// bench_latency's server: legikd started as a child process on 127.0.0.1 (any free port),
// serving the synthetic walk at a given rate, and what /proc says about it.

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>
#include <sys/types.h>

namespace legik::bench {

//! CPU time and memory of a process at one instant.
struct ProcessSample {
  double wall_s = 0.0;    //!< steady clock
  double cpu_s = 0.0;     //!< user + system time
  double rss_kb = 0.0;    //!< VmRSS
  double hwm_kb = 0.0;    //!< VmHWM (peak resident)
};

//! The cumulative bucket counts of one Prometheus histogram in `text` (legikd's /metrics), in
//! order, with their upper bounds in microseconds (the last +inf); empty when it is absent.
struct HistogramCounts {
  std::vector<double> bounds_us;
  std::vector<double> cumulative;
};
[[nodiscard]] HistogramCounts parse_histogram(const std::string& text, const std::string& name);
//! Quantile q of the frames counted in `after` but not in `before` (the same histogram read
//! twice), interpolated linearly inside its bucket; 0 when none.
[[nodiscard]] double histogram_quantile(const HistogramCounts& before, const HistogramCounts& after, double q);
//! The share of those frames at or under `bound_us` (a bucket bound: exact, not interpolated).
[[nodiscard]] double histogram_share_under(const HistogramCounts& before, const HistogramCounts& after,
                                           double bound_us);

//! CPU time used between two samples as a share of one core.
[[nodiscard]] double cpu_share(const ProcessSample& before, const ProcessSample& after) noexcept;

//! This process's CPU time (getrusage) and wall clock; memory fields are 0.
[[nodiscard]] ProcessSample self_sample() noexcept;

class LegikdProcess {
 public:
  //! Starts `exe` with a config that serves the synthetic walk at `rate_hz` (looped, 10 s) and
  //! waits (at most 60 s) for its "listening on" line. Throws std::runtime_error on failure.
  //! `extra_args` go on legikd's command line after the bench's own (e.g. --vmc HOST:PORT).
  LegikdProcess(const std::string& exe, double rate_hz, const std::vector<std::string>& extra_args = {});
  //! SIGTERM, then SIGKILL after 3 s.
  ~LegikdProcess();
  LegikdProcess(const LegikdProcess&) = delete;
  LegikdProcess& operator=(const LegikdProcess&) = delete;

  [[nodiscard]] const std::string& host() const noexcept { return host_; }
  [[nodiscard]] unsigned short port() const noexcept { return port_; }
  //! Reads /proc/PID/stat and /proc/PID/status.
  [[nodiscard]] ProcessSample sample() const;
  //! The body of `GET path` (HTTP/1.0, at most 2 s). Throws std::runtime_error on failure.
  [[nodiscard]] std::string http_get(const std::string& path) const;

 private:
  void shutdown() noexcept;

  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string config_path_;
  std::string host_;
  unsigned short port_ = 0;
};

//! A UDP socket on 127.0.0.1 (any free port) that a thread drains and counts: the receiver of
//! legikd's UDP outputs (VMC, NatNet server) during a bench run, so that their sends cost what
//! they cost with a real receiver. With `natnet_server_port` it also sends a NatNet CONNECT and
//! then a KEEPALIVE every second to 127.0.0.1:port, so that legikd's NatNet server streams to it.
class UdpSink {
 public:
  explicit UdpSink(unsigned short natnet_server_port = 0);
  ~UdpSink();
  UdpSink(const UdpSink&) = delete;
  UdpSink& operator=(const UdpSink&) = delete;

  [[nodiscard]] unsigned short port() const noexcept { return port_; }
  [[nodiscard]] std::uint64_t datagrams() const noexcept { return datagrams_.load(); }
  [[nodiscard]] std::uint64_t bytes() const noexcept { return bytes_.load(); }

 private:
  void run();

  int fd_ = -1;
  unsigned short port_ = 0;
  unsigned short natnet_port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> datagrams_{0};
  std::atomic<std::uint64_t> bytes_{0};
  std::thread thread_;
};

}  // namespace legik::bench
