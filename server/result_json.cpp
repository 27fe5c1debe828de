#include "server/result_json.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <span>

#include <fmt/compile.h>
#include <nlohmann/json.hpp>

namespace legik::server {
namespace {

std::string_view chain_status(SolveStatus s) noexcept {
  switch (s) {
    case SolveStatus::Converged: return "converged";
    case SolveStatus::Degraded: return "degraded";
    case SolveStatus::InvalidInput: return "missing_input";
  }
  return "missing_input";
}

void append(fmt::memory_buffer& out, std::string_view s) { out.append(s.data(), s.data() + s.size()); }

//! [a,b,...], each as append_json_micro.
void append_micro_array(fmt::memory_buffer& out, std::span<const double> values) {
  out.push_back('[');
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i != 0) out.push_back(',');
    append_json_micro(out, values[i]);
  }
  out.push_back(']');
}

void append_vec(fmt::memory_buffer& out, const Vec3& v) {
  if (!v.allFinite()) {
    append(out, "null");
    return;
  }
  append_micro_array(out, {v.data(), 3});
}

void append_joint(fmt::memory_buffer& out, const ChainFrame& chain, std::size_t j,
                  std::string_view name, const Subscription& sub) {
  const bool solved = chain.status != SolveStatus::InvalidInput;
  const Vec3& measured = chain.measured[j];
  const bool seen = measured.allFinite();
  append(out, "{\"name\":");
  append_json_string(out, name);
  if (sub.has(JointField::Pos)) {
    append(out, ",\"pos\":");
    if (solved) {
      append_vec(out, chain.pos[j]);
    } else {
      append(out, "null");
    }
  }
  if (sub.has(JointField::Measured)) {
    append(out, ",\"measured\":");
    append_vec(out, measured);
  }
  if (sub.has(JointField::ErrM)) {
    append(out, ",\"err_m\":");
    const Vec3& estimate = chain.estimate[j].allFinite() ? chain.estimate[j] : chain.pos[j];
    append_json_micro(out, solved && seen ? (estimate - measured).norm()
                                          : std::numeric_limits<double>::quiet_NaN());
  }
  if (sub.has(JointField::QuatXyzw)) {
    append(out, ",\"quat_xyzw\":");
    const Quat& q = chain.quat[j];
    if (solved && q.coeffs().allFinite()) {
      append_micro_array(out, {q.coeffs().data(), 4});  // Eigen stores x, y, z, w
    } else {
      append(out, "null");
    }
  }
  out.push_back('}');
}

void append_chain(fmt::memory_buffer& out, const ChainFrame& chain, std::size_t c,
                  const ChainInfo& info, const Subscription& sub) {
  append(out, "{\"name\":");
  append_json_string(out, info.name);
  if (!info.subject.empty()) {
    append(out, ",\"subject\":");
    append_json_string(out, info.subject);
  }
  // Which algorithm solved this frame: it can change live (set_algorithm).
  append(out, ",\"algorithm\":");
  append_json_string(out, info.algorithm);
  append(out, ",\"variant\":");
  append_json_string(out, info.variant);
  fmt::format_to(fmt::appender(out), FMT_COMPILE(",\"status\":\"{}\",\"iterations\":{},\"residual_m\":"),
                 chain.calibrating ? "calibrating" : chain_status(chain.status), chain.iterations);
  append_json_number(out, chain.status == SolveStatus::InvalidInput
                              ? std::numeric_limits<double>::quiet_NaN()
                              : chain.residual_m);
  if (chain.calibrating) {
    fmt::format_to(fmt::appender(out), FMT_COMPILE(",\"calibration\":{{\"frames\":{},\"needed\":{}}}"),
                   chain.calibration_frames, chain.calibration_needed);
  }
  append(out, ",\"joints\":[");
  bool first = true;
  const std::size_t n = std::min(chain.joint_count, info.joints.size());
  for (std::size_t j = 0; j < n; ++j) {
    if (!sub.wants_joint(c, j)) continue;
    if (!first) out.push_back(',');
    first = false;
    append_joint(out, chain, j, info.joints[j], sub);
  }
  append(out, "]}");
}

}  // namespace

void append_json_string(fmt::memory_buffer& out, std::string_view s) {
  out.push_back('"');
  const bool plain = std::all_of(s.begin(), s.end(), [](char ch) {
    return ch != '"' && ch != '\\' && static_cast<unsigned char>(ch) >= 0x20;
  });
  if (plain) {  // names, labels: one copy
    append(out, s);
    out.push_back('"');
    return;
  }
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out.push_back('\\');
      out.push_back(ch);
    } else if (u < 0x20) {
      fmt::format_to(fmt::appender(out), "\\u{:04x}", static_cast<unsigned>(u));
    } else {
      out.push_back(ch);
    }
  }
  out.push_back('"');
}

void append_json_number(fmt::memory_buffer& out, double v) {
  if (!std::isfinite(v)) {
    append(out, "null");
    return;
  }
  fmt::format_to(fmt::appender(out), FMT_COMPILE("{}"), v);
}

void append_json_micro(fmt::memory_buffer& out, double v) {
  if (!std::isfinite(v)) {
    append(out, "null");
    return;
  }
  constexpr std::int64_t kScale = 1'000'000;
  const double scaled = v * static_cast<double>(kScale);
  if (!(std::fabs(scaled) < 9e15)) {  // beyond what an int64 holds exactly: as it is
    append_json_number(out, v);
    return;
  }
  // Rounded half away from zero, as std::round (without its libm call).
  auto n = static_cast<std::int64_t>(scaled + (scaled < 0.0 ? -0.5 : 0.5));
  // Written in place: sign, at most 10 whole digits (|v| < 9e9), point, 6 decimals.
  const std::size_t at = out.size();
  out.resize(at + 18);
  char* p = out.data() + at;
  if (n < 0) {
    *p++ = '-';
    n = -n;
  } else if (n == 0) {  // also what rounds to zero from below: "0", not "-0"
    *p++ = '0';
    out.resize(at + 1);
    return;
  }
  auto whole = static_cast<std::uint64_t>(n / kScale);
  auto fraction = static_cast<std::uint64_t>(n % kScale);
  std::array<char, 10> digits{};
  std::size_t count = 0;
  do {
    digits[count++] = static_cast<char>('0' + whole % 10);
    whole /= 10;
  } while (whole != 0);
  while (count > 0) *p++ = digits[--count];
  if (fraction != 0) {
    int len = 6;
    while (fraction % 10 == 0) {  // fraction != 0: a non-zero digit stops it
      fraction /= 10;
      --len;
    }
    *p = '.';
    for (int i = len; i > 0; --i) {
      p[i] = static_cast<char>('0' + fraction % 10);
      fraction /= 10;
    }
    p += len + 1;
  }
  out.resize(static_cast<std::size_t>(p - out.data()));
}

std::string_view FrameWriter::write(const FrameRecord& frame, const StreamInfo& info,
                                    const Subscription& sub) {
  buf_.clear();
  fmt::format_to(fmt::appender(buf_),
                 FMT_COMPILE("{{\"op\":\"frame\",\"seq\":{},\"source_frame\":{},\"status\":\"{}\","
                             "\"t\":{{\"capture_ns\":{},\"rx_ns\":{},\"solved_ns\":{},\"pub_ns\":{}}},"
                             "\"lat_us\":{{\"solve\":"),
                 frame.seq, frame.source_frame, to_string(frame.status), frame.t.capture_ns,
                 frame.t.rx_ns, frame.t.solved_ns, frame.t.pub_ns);
  append_json_micro(buf_, frame.solve_us);
  append(buf_, ",\"total\":");
  append_json_micro(buf_, frame.total_us);
  append(buf_, "},\"chains\":[");
  bool first = true;
  const std::size_t n = std::min(frame.chains.size(), info.chains.size());
  for (std::size_t c = 0; c < n; ++c) {
    if (!sub.wants_chain(c)) continue;
    if (!first) buf_.push_back(',');
    first = false;
    append_chain(buf_, frame.chains[c], c, info.chains[c], sub);
  }
  append(buf_, "]}");
  return {buf_.data(), buf_.size()};
}

namespace {

nlohmann::json chain_list(const StreamInfo& info) {
  nlohmann::json chains = nlohmann::json::array();
  for (const ChainInfo& c : info.chains) {
    nlohmann::json chain = {{"name", c.name},
                            {"model", c.model},
                            {"algorithm", c.algorithm},
                            {"variant", c.variant},
                            {"markerset", c.markerset},
                            {"joints", c.joints},
                            {"inputs", c.inputs}};
    if (!c.subject.empty()) chain["subject"] = c.subject;
    chains.push_back(std::move(chain));
  }
  return chains;
}

nlohmann::json subject_list(const StreamInfo& info) {
  nlohmann::json subjects = nlohmann::json::array();
  for (const SubjectInfo& s : info.subjects) {
    nlohmann::json names = nlohmann::json::array();
    for (const std::size_t c : s.chains) {
      if (c < info.chains.size()) names.push_back(info.chains[c].name);
    }
    subjects.push_back({{"name", s.name}, {"state", to_string(s.state)}, {"chains", std::move(names)},
                        {"unmatched", s.unmatched}});
  }
  return subjects;
}

}  // namespace

std::string hello_message(const StreamInfo& info, std::string_view server) {
  const nlohmann::json j = {
      {"op", "hello"},
      {"schema", "legik/1"},
      {"server", server},
      {"session", info.session},
      {"source",
       {{"kind", info.source.kind}, {"name", info.source.name}, {"rate_hz", info.source.rate_hz}}},
      {"up", info.up},
      {"units", "m"},
      {"chains", chain_list(info)},
      {"subjects", subject_list(info)}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string subjects_message(const StreamInfo& info) {
  const nlohmann::json j = {{"op", "subjects"}, {"subjects", subject_list(info)}, {"chains", chain_list(info)}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string subscribed_message(const Subscription& sub, const StreamInfo& info) {
  nlohmann::json chains = nlohmann::json::array();
  nlohmann::json joints = nlohmann::json::array();
  for (std::size_t c = 0; c < info.chains.size(); ++c) {
    if (!sub.wants_chain(c)) continue;
    chains.push_back(chain_key(info.chains[c]));
    for (std::size_t k = 0; k < info.chains[c].joints.size(); ++k) {
      if (sub.wants_joint(c, k)) joints.push_back(chain_key(info.chains[c]) + "." + info.chains[c].joints[k]);
    }
  }
  nlohmann::json fields = nlohmann::json::array();
  if (sub.has(JointField::Pos)) fields.push_back("pos");
  if (sub.has(JointField::Measured)) fields.push_back("measured");
  if (sub.has(JointField::ErrM)) fields.push_back("err_m");
  if (sub.has(JointField::QuatXyzw)) fields.push_back("quat_xyzw");
  const nlohmann::json j = {{"op", "subscribed"}, {"rate_hz", sub.rate_hz},
                            {"divisor", sub.divisor}, {"chains", std::move(chains)},
                            {"joints", std::move(joints)}, {"fields", std::move(fields)},
                            {"stats", sub.stats}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string error_message(std::string_view code, std::string_view message) {
  const nlohmann::json j = {{"op", "error"}, {"code", code}, {"message", message}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace legik::server
