#include "server/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include <fmt/format.h>

#include "server/result_json.hpp"

namespace legik::server {
namespace {

constexpr std::array<double, 6> kSteps = {1.0, 1.5, 2.0, 3.0, 5.0, 7.0};

// Bucket upper bounds, computed once at compile time (record() runs per frame).
constexpr std::array<double, LatencyHistogram::kBuckets - 1> make_bounds() {
  std::array<double, LatencyHistogram::kBuckets - 1> b{};
  double decade = 1.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (i > 0 && i % kSteps.size() == 0) decade *= 10.0;
    b[i] = kSteps[i % kSteps.size()] * decade;
  }
  return b;
}
constexpr auto kBounds = make_bounds();

void histogram_text(fmt::memory_buffer& out, std::string_view name, std::string_view help,
                    const LatencyHistogram& h) {
  auto o = fmt::appender(out);
  fmt::format_to(o, "# HELP {} {}\n# TYPE {} histogram\n", name, help, name);
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < LatencyHistogram::kBuckets; ++i) {
    cumulative += h.bucket_count(i);
    const double b = LatencyHistogram::bound(i);
    if (std::isinf(b)) {
      fmt::format_to(o, "{}_bucket{{le=\"+Inf\"}} {}\n", name, cumulative);
    } else {
      fmt::format_to(o, "{}_bucket{{le=\"{:.6g}\"}} {}\n", name, b * 1e-6, cumulative);
    }
  }
  fmt::format_to(o, "{}_sum {:.9g}\n{}_count {}\n", name, h.sum() * 1e-6, name, h.count());
}

void counter_text(fmt::memory_buffer& out, std::string_view name, std::string_view type,
                  std::string_view help, std::uint64_t value) {
  fmt::format_to(fmt::appender(out), "# HELP {} {}\n# TYPE {} {}\n{} {}\n", name, help, name,
                 type, name, value);
}

void quantiles_json(fmt::memory_buffer& out, const LatencyHistogram& h) {
  fmt::format_to(fmt::appender(out), "{{\"p50\":{:.1f},\"p95\":{:.1f},\"p99\":{:.1f},\"max\":{:.1f},\"n\":{}}}",
                 h.quantile(0.50), h.quantile(0.95), h.quantile(0.99), h.max(), h.count());
}

// A Prometheus label value: backslash, double quote and newline escaped.
void label_value(fmt::memory_buffer& out, std::string_view v) {
  for (const char ch : v) {
    if (ch == '\\' || ch == '"') {
      out.push_back('\\');
      out.push_back(ch);
    } else if (ch == '\n') {
      out.push_back('\\');
      out.push_back('n');
    } else {
      out.push_back(ch);
    }
  }
}

constexpr int state_value(SubjectState s) noexcept {
  switch (s) {
    case SubjectState::Calibrating: return 0;
    case SubjectState::Tracking: return 1;
    case SubjectState::Absent: return 2;
  }
  return 2;
}

void subjects_text(fmt::memory_buffer& out, const std::vector<SubjectCounters>& subjects) {
  auto o = fmt::appender(out);
  fmt::format_to(o, "# HELP legik_subject_state Each subject's state: 0 calibrating, 1 tracking, 2 absent.\n"
                    "# TYPE legik_subject_state gauge\n");
  for (const SubjectCounters& s : subjects) {
    fmt::format_to(o, "legik_subject_state{{subject=\"");
    label_value(out, s.name);
    fmt::format_to(o, "\"}} {}\n", state_value(s.state));
  }
  fmt::format_to(o, "# HELP legik_subject_chain_solves_total Chain frames per subject by solve status "
                    "(missing_input: not solved, inputs missing or still calibrating).\n"
                    "# TYPE legik_subject_chain_solves_total counter\n");
  for (const SubjectCounters& s : subjects) {
    for (const auto& [status, n] : {std::pair<std::string_view, std::uint64_t>{"converged", s.converged},
                                    {"degraded", s.degraded},
                                    {"missing_input", s.missing_input}}) {
      fmt::format_to(o, "legik_subject_chain_solves_total{{subject=\"");
      label_value(out, s.name);
      fmt::format_to(o, "\",status=\"{}\"}} {}\n", status, n);
    }
  }
}

}  // namespace

double LatencyHistogram::bound(std::size_t i) noexcept {
  if (i + 1 >= kBuckets) return std::numeric_limits<double>::infinity();
  return kBounds[i];
}

void LatencyHistogram::record(double us) noexcept {
  if (!std::isfinite(us) || us < 0.0) us = 0.0;
  const auto it = std::lower_bound(kBounds.begin(), kBounds.end(), us);
  const auto i = static_cast<std::size_t>(it - kBounds.begin());
  ++counts_[i];
  ++count_;
  sum_ += us;
  max_ = std::max(max_, us);
}

double LatencyHistogram::quantile(double q) const noexcept {
  if (count_ == 0) return 0.0;
  const double rank = std::clamp(q, 0.0, 1.0) * static_cast<double>(count_);
  std::uint64_t below = 0;
  for (std::size_t i = 0; i < kBuckets; ++i) {
    const std::uint64_t n = counts_[i];
    if (n > 0 && static_cast<double>(below + n) >= rank) {
      const double lo = i == 0 ? 0.0 : bound(i - 1);
      const double hi = std::min(bound(i), max_);
      const double frac = (rank - static_cast<double>(below)) / static_cast<double>(n);
      return std::min(lo + std::clamp(frac, 0.0, 1.0) * std::max(0.0, hi - lo), max_);
    }
    below += n;
  }
  return max_;
}

void Metrics::record_latency(double solve, double total) noexcept {
  solve_us.record(solve);
  total_us.record(total);
  window_solve_us.record(solve);
  window_total_us.record(total);
}

void Metrics::roll_window() noexcept {
  last_solve_us = window_solve_us;
  last_total_us = window_total_us;
  window_solve_us.reset();
  window_total_us.reset();
}

void Metrics::set_subjects(const StreamInfo& info) {
  const bool same = subjects.size() == info.subjects.size() &&
                    std::equal(subjects.begin(), subjects.end(), info.subjects.begin(),
                               [](const SubjectCounters& a, const SubjectInfo& b) { return a.name == b.name; });
  if (!same) {
    std::vector<SubjectCounters> next;
    next.reserve(info.subjects.size());
    for (const SubjectInfo& s : info.subjects) {
      const auto it = std::find_if(subjects.begin(), subjects.end(),
                                   [&](const SubjectCounters& c) { return c.name == s.name; });
      next.push_back(it != subjects.end() ? *it : SubjectCounters{s.name});
    }
    subjects = std::move(next);
  }
  chain_subject_ = filled_no_subject();
  for (std::size_t k = 0; k < info.subjects.size(); ++k) {
    subjects[k].state = info.subjects[k].state;
    for (const std::size_t c : info.subjects[k].chains) {
      if (c < chain_subject_.size()) chain_subject_[c] = static_cast<std::uint8_t>(k);
    }
  }
}

void Metrics::count_subject_chains(const std::vector<ChainFrame>& chains) noexcept {
  const std::size_t n = std::min(chains.size(), chain_subject_.size());
  for (std::size_t c = 0; c < n; ++c) {
    const std::uint8_t k = chain_subject_[c];
    if (k == kNoSubject) continue;
    SubjectCounters& s = subjects[k];
    switch (chains[c].status) {
      case SolveStatus::Converged: ++s.converged; break;
      case SolveStatus::Degraded: ++s.degraded; break;
      case SolveStatus::InvalidInput: ++s.missing_input; break;
    }
  }
}

std::string prometheus_text(const Metrics& m, std::span<const ClientStats> clients) {
  fmt::memory_buffer out;
  const Counters& c = m.counters;
  counter_text(out, "legik_frames_in_total", "counter", "Frames received from the source.", c.frames_in);
  counter_text(out, "legik_frames_solved_total", "counter", "Frames solved.", c.frames_solved);
  counter_text(out, "legik_frames_published_total", "counter", "Frames published (seq).", c.frames_published);
  counter_text(out, "legik_frames_dropped_total", "counter",
               "Frames the source skipped (a replay that fell more than 100 ms behind its clock).", c.frames_dropped);
  counter_text(out, "legik_frames_degraded_total", "counter", "Frames published as degraded.", c.frames_degraded);
  counter_text(out, "legik_frames_over_budget_total", "counter", "Frames not solved within budget_us.",
               c.frames_over_budget);
  counter_text(out, "legik_malformed_input_total", "counter",
               "Malformed source packets and client messages.", c.malformed_input);
  counter_text(out, "legik_clients", "gauge", "WebSocket clients connected.", c.clients);
  counter_text(out, "legik_clients_total", "counter", "WebSocket clients accepted.", c.clients_total);
  counter_text(out, "legik_clients_rejected_total", "counter",
               "WebSocket upgrades refused (limit, origin, subprotocol).", c.clients_rejected);
  counter_text(out, "legik_http_rejected_host_total", "counter",
               "HTTP requests refused with 421 because their Host header is not served here.", c.http_rejected_host);
  counter_text(out, "legik_http_connections_rejected_total", "counter",
               "TCP connections closed at accept: HTTP connection limit, or per-address limit.",
               c.http_connections_rejected);
  counter_text(out, "legik_client_rate_limited_total", "counter",
               "Client control messages refused as too frequent (rate_limited error, not carried out).",
               c.client_rate_limited);
  counter_text(out, "legik_client_drops_total", "counter",
               "Frames dropped from slow clients' queues.", c.client_drops);
  counter_text(out, "legik_udp_datagrams_total", "counter", "UDP datagrams sent.", c.udp_datagrams);
  counter_text(out, "legik_udp_errors_total", "counter", "UDP sends that failed.", c.udp_errors);
  counter_text(out, "legik_vmc_packets_total", "counter", "VMC (OSC) packets sent.", c.vmc_packets);
  counter_text(out, "legik_vmc_errors_total", "counter",
               "VMC sends that failed (target refused, socket buffer full).", c.vmc_errors);
  counter_text(out, "legik_nats_published_total", "counter",
               "NATS messages published (frames, hello, stats, hello replies).", c.nats_published);
  counter_text(out, "legik_nats_dropped_total", "counter",
               "Frames not published to NATS: hand-off full (broker slow) or broker away.", c.nats_dropped);
  counter_text(out, "legik_nats_errors_total", "counter", "NATS publishes that failed and client errors.",
               c.nats_errors);
  counter_text(out, "legik_nats_reconnects_total", "counter", "NATS reconnections after a lost connection.",
               c.nats_reconnects);
  counter_text(out, "legik_nats_connected", "gauge", "1 while connected to the NATS broker.", c.nats_connected);
  counter_text(out, "legik_natnet_malformed_total", "counter",
               "NatNet datagrams that did not parse or came from another host.", c.natnet_malformed);
  counter_text(out, "legik_natnet_kernel_drops_total", "counter",
               "NatNet datagrams the kernel dropped before legikd read them (socket receive buffer full).",
               c.natnet_kernel_drops);
  counter_text(out, "legik_natnet_handshakes_total", "counter",
               "NatNet server info answers (connects and reconnects).", c.natnet_handshakes);
  counter_text(out, "legik_natnet_model_defs_total", "counter", "NatNet model definitions received.",
               c.natnet_model_defs);
  const NatNetServerStats& ns = c.natnet_server;
  counter_text(out, "legik_natnet_server_packets_total", "counter",
               "Datagrams the NatNet server output sent (frames and command replies).", ns.packets);
  counter_text(out, "legik_natnet_server_frames_total", "counter",
               "Frames the NatNet server output sent (one per unicast client).", ns.frames);
  counter_text(out, "legik_natnet_server_requests_total", "counter",
               "Command datagrams the NatNet server output parsed.", ns.requests);
  counter_text(out, "legik_natnet_server_bad_requests_total", "counter",
               "Command datagrams the NatNet server output could not parse (garbage, truncated).",
               ns.bad_requests);
  counter_text(out, "legik_natnet_server_send_errors_total", "counter",
               "NatNet server output sends that failed.", ns.send_errors);
  counter_text(out, "legik_natnet_server_clients", "gauge", "NatNet server output clients connected.",
               ns.clients);
  counter_text(out, "legik_natnet_server_clients_timed_out_total", "counter",
               "NatNet server output clients dropped after their keep-alive timeout.", ns.clients_timed_out);
  counter_text(out, "legik_record_frames_total", "counter", "Frames in the recording (flushed).", c.record_frames);
  counter_text(out, "legik_record_dropped_total", "counter", "Frames not recorded.", c.record_dropped);
  counter_text(out, "legik_record_errors_total", "counter", "Recording flushes that failed.", c.record_errors);
  auto o = fmt::appender(out);
  fmt::format_to(o, "# HELP legik_client_sent_total Frames sent to each connected client.\n"
                    "# TYPE legik_client_sent_total counter\n");
  for (const ClientStats& s : clients) fmt::format_to(o, "legik_client_sent_total{{client=\"{}\"}} {}\n", s.id, s.sent);
  fmt::format_to(o, "# HELP legik_client_dropped_total Frames dropped for each connected client.\n"
                    "# TYPE legik_client_dropped_total counter\n");
  for (const ClientStats& s : clients) fmt::format_to(o, "legik_client_dropped_total{{client=\"{}\"}} {}\n", s.id, s.dropped);
  fmt::format_to(o, "# HELP legik_output_packets_total Packets each output sent (udp, vmc, natnet).\n"
                    "# TYPE legik_output_packets_total counter\n");
  for (const OutputInfo& x : m.outputs) {
    if (x.packets != nullptr) fmt::format_to(o, "legik_output_packets_total{{output=\"{}\"}} {}\n", x.kind, *x.packets);
  }
  fmt::format_to(o, "# HELP legik_output_errors_total Sends that failed, per output.\n"
                    "# TYPE legik_output_errors_total counter\n");
  for (const OutputInfo& x : m.outputs) {
    if (x.errors != nullptr) fmt::format_to(o, "legik_output_errors_total{{output=\"{}\"}} {}\n", x.kind, *x.errors);
  }
  subjects_text(out, m.subjects);
  histogram_text(out, "legik_solve_seconds", "Per-frame solve time.", m.solve_us);
  histogram_text(out, "legik_total_seconds", "Receive to publish time.", m.total_us);
  histogram_text(out, "legik_first_send_seconds",
                 "Receive to the frame's first WebSocket send issued (legikd without sender threads).",
                 m.first_send_us);
  histogram_text(out, "legik_record_flush_seconds", "Recording flush time (write + fdatasync).", m.record_flush_us);
  return fmt::to_string(out);
}

std::string stats_message(const Metrics& m, const ClientStats& you) {
  fmt::memory_buffer out;
  const Counters& c = m.counters;
  fmt::format_to(fmt::appender(out),
                 "{{\"op\":\"stats\",\"frames\":{{\"in\":{},\"solved\":{},\"published\":{},"
                 "\"dropped\":{},\"degraded\":{},\"over_budget\":{}}},\"malformed\":{},"
                 "\"clients\":{},\"client\":{{\"id\":{},\"sent\":{},\"dropped\":{}}},"
                 "\"lat_us\":{{\"solve\":",
                 c.frames_in, c.frames_solved, c.frames_published, c.frames_dropped,
                 c.frames_degraded, c.frames_over_budget, c.malformed_input, c.clients, you.id,
                 you.sent, you.dropped);
  quantiles_json(out, m.last_solve_us);
  fmt::format_to(fmt::appender(out), ",\"total\":");
  quantiles_json(out, m.last_total_us);
  fmt::format_to(fmt::appender(out), "}},\"outputs\":[");
  for (std::size_t i = 0; i < m.outputs.size(); ++i) {
    const OutputInfo& x = m.outputs[i];
    fmt::format_to(fmt::appender(out), "{}{{\"kind\":", i > 0 ? "," : "");
    append_json_string(out, x.kind);
    fmt::format_to(fmt::appender(out), ",\"targets\":[");
    for (std::size_t t = 0; t < x.targets.size(); ++t) {
      if (t > 0) out.push_back(',');
      append_json_string(out, x.targets[t]);
    }
    fmt::format_to(fmt::appender(out), "],\"packets\":{},\"errors\":{}}}", x.packets ? *x.packets : 0,
                   x.errors ? *x.errors : 0);
  }
  fmt::format_to(fmt::appender(out), "],\"subjects\":[");
  for (std::size_t i = 0; i < m.subjects.size(); ++i) {
    const SubjectCounters& s = m.subjects[i];
    fmt::format_to(fmt::appender(out), "{}{{\"name\":", i > 0 ? "," : "");
    append_json_string(out, s.name);
    fmt::format_to(fmt::appender(out),
                   ",\"state\":\"{}\",\"chains\":{{\"converged\":{},\"degraded\":{},\"missing_input\":{}}}}}",
                   to_string(s.state), s.converged, s.degraded, s.missing_input);
  }
  fmt::format_to(fmt::appender(out), "]}}");
  return fmt::to_string(out);
}

std::string status_line(const Metrics& m, const Counters& since, double seconds) {
  const Counters& c = m.counters;
  const double s = seconds > 0.0 ? seconds : 1.0;
  const auto rate = [s](std::uint64_t now, std::uint64_t then) { return static_cast<double>(now - then) / s; };
  return fmt::format(
      "in {:.0f}/s solved {:.0f}/s published {:.0f}/s dropped {} degraded {} clients {} client-drops {} "
      "solve p50 {:.1f} p99 {:.1f} us, total p50 {:.1f} p99 {:.1f} max {:.1f} us",
      rate(c.frames_in, since.frames_in), rate(c.frames_solved, since.frames_solved),
      rate(c.frames_published, since.frames_published), c.frames_dropped - since.frames_dropped,
      c.frames_degraded - since.frames_degraded, c.clients, c.client_drops - since.client_drops,
      m.last_solve_us.quantile(0.5), m.last_solve_us.quantile(0.99), m.last_total_us.quantile(0.5),
      m.last_total_us.quantile(0.99), m.last_total_us.max());
}

}  // namespace legik::server
