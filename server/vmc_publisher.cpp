#include "server/vmc_publisher.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "config/config_error.hpp"
#include "server/udp_publisher.hpp"

namespace legik::server {
Vec3 to_unity(const Vec3& p) noexcept { return {-p.x(), p.y(), p.z()}; }

Quat to_unity(const Quat& q) noexcept { return {q.w(), q.x(), -q.y(), -q.z()}; }

std::vector<VmcTarget> vmc_targets(const std::vector<VmcTargetConfig>& config, double source_rate_hz) {
  std::vector<VmcTarget> out;
  for (std::size_t i = 0; i < config.size(); ++i) {
    const VmcTargetConfig& c = config[i];
    VmcTarget t;
    t.to = parse_udp_destination(vmc_target(c.target, "/outputs/vmc/" + std::to_string(i) + "/target"));
    t.bundle = c.bundle;
    t.scale = c.scale;
    t.subject = c.subject;
    if (c.rate_hz > 0.0) {
      const double ratio = source_rate_hz / c.rate_hz;
      const double every = std::round(ratio);
      if (!(every >= 1.0) || std::abs(ratio - every) > 1e-6 * ratio) {
        throw std::invalid_argument(fmt::format(
            "/outputs/vmc/{}/rate_hz: {} Hz does not divide the source rate {} Hz into an integer", i,
            c.rate_hz, source_rate_hz));
      }
      t.every = static_cast<std::uint64_t>(every);
    }
    out.push_back(t);
  }
  return out;
}

VmcPublisher::VmcPublisher(asio::io_context& io, Metrics& metrics, const std::vector<ChainInfo>& chains,
                           const Mat3& to_bone_frame, std::vector<VmcTarget> targets, bool subjects_can_appear)
    : metrics_(metrics), to_bone_frame_(to_bone_frame), targets_(std::move(targets)),
      target_subject_(targets_.size(), kNoSubject), start_ns_(realtime_ns()) {
  resolve_targets(chains, subjects_can_appear, false);
  for (const VmcTarget& t : targets_) {
    auto s = std::make_unique<udp::socket>(io, udp::v4());
    s->non_blocking(true);
    // Bound to loopback for a loopback target (an unbound socket would take 0.0.0.0).
    if (t.to.address().is_loopback()) s->bind({asio::ip::address_v4::loopback(), 0});
    s->connect(t.to);
    sockets_.push_back(std::move(s));
  }
}

void VmcPublisher::resolve_targets(const std::vector<ChainInfo>& chains, bool subjects_can_appear, bool started) {
  subjects_ = subjects_of(chains);
  if (subjects_.empty() && !subjects_can_appear) {
    throw std::invalid_argument("VMC output: needs the two leg chains, the stream has 0");
  }
  bones_.resize(subjects_.size());
  posed_.assign(subjects_.size(), false);
  for (std::size_t k = 0; k < subjects_.size(); ++k) {
    if (bones_[k]) continue;
    try {
      bones_[k].emplace(chains, subjects_[k], to_bone_frame_, "VMC");
    } catch (const std::invalid_argument& e) {
      if (!started) throw;
      // A new subject that is not two legs: its targets keep waiting, the others keep sending.
      spdlog::error("{}", e.what());
    }
  }
  for (std::size_t i = 0; i < targets_.size(); ++i) {
    if (target_subject_[i] != kNoSubject) continue;  // existing subjects keep their index
    const std::string& name = targets_[i].subject;
    const SubjectChains* s = name.empty() ? (subjects_.empty() ? nullptr : &subjects_.front())
                                          : find_subject(subjects_, name);
    if (s == nullptr && !subjects_can_appear) {
      throw ConfigError(fmt::format("/outputs/vmc/{}/subject", i),
                        fmt::format("\"{}\": the stream has no such subject (subjects: {})", name,
                                    subject_list(subjects_)));
    }
    if (s == nullptr) {
      if (!started) {
        spdlog::warn("VMC target {}: no subject \"{}\" in the stream yet (subjects: {}); nothing is sent to it "
                     "until one appears",
                     i, name, subject_list(subjects_));
      }
      continue;
    }
    const auto k = static_cast<std::size_t>(s - subjects_.data());
    if (!bones_[k]) continue;
    target_subject_[i] = k;
    if (started) spdlog::info("VMC target {} now sends subject \"{}\"", i, s->name);
  }
}

void VmcPublisher::on_stream_changed(const StreamInfo& info) { resolve_targets(info.chains, true, true); }

const BoneFrame& VmcPublisher::bones() const noexcept {
  static const BoneFrame none{};
  if (target_subject_.empty() || target_subject_.front() == kNoSubject) return none;
  return bones_[target_subject_.front()]->bones();
}

void VmcPublisher::publish(const FrameRecord& frame) {
  std::fill(posed_.begin(), posed_.end(), false);
  const auto time_s = static_cast<float>(static_cast<double>(frame.t.pub_ns - start_ns_) * 1e-9);
  for (std::size_t i = 0; i < targets_.size(); ++i) {
    const std::size_t k = target_subject_[i];
    if (k == kNoSubject || frame.seq % targets_[i].every != 0) continue;
    if (subjects_[k].first + 2 > frame.chains.size()) continue;
    if (!posed_[k]) {
      bones_[k]->update(frame);
      posed_[k] = true;
    }
    send_frame(i, bones_[k]->bones(), time_s);
  }
}

void VmcPublisher::write_bone(std::string_view address, std::string_view name, const Vec3& pos,
                              const Quat& rot, double scale) noexcept {
  const Vec3 p = to_unity(pos) * scale;
  const Quat q = to_unity(rot);
  osc_.begin_message(address, "sfffffff");
  osc_.add_string(name);
  for (double v : {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()}) osc_.add_float(static_cast<float>(v));
  osc_.end_message();
}

// Bundled: the whole frame in one packet. Plain: each message is sent as it is written.
void VmcPublisher::send_frame(std::size_t target, const BoneFrame& bones, float time_s) {
  const VmcTarget& t = targets_[target];
  const auto next = [this, &t, target] {
    if (!t.bundle) {
      flush(target);
      osc_.clear();
    }
  };
  if (t.bundle) {
    osc_.begin_bundle();
  } else {
    osc_.clear();
  }
  write_bone("/VMC/Ext/Root/Pos", "root", Vec3::Zero(), Quat::Identity(), 1.0);
  next();
  for (Bone b : all_bones()) {
    const BonePose& p = bones[static_cast<std::size_t>(b)];
    if (!p.local_tracked) continue;
    write_bone("/VMC/Ext/Bone/Pos", bone_name(b), p.local_pos, p.local_rot, t.scale);
    next();
  }
  osc_.begin_message("/VMC/Ext/OK", "i");
  osc_.add_int(1);
  osc_.end_message();
  next();
  osc_.begin_message("/VMC/Ext/T", "f");
  osc_.add_float(time_s);
  osc_.end_message();
  if (t.bundle || osc_.size() > 0) flush(target);
}

void VmcPublisher::flush(std::size_t target) {
  const auto bytes = osc_.bytes();
  if (bytes.empty()) {
    ++metrics_.counters.vmc_errors;  // cannot happen within kVmcMaxPacket; counted if it does
    return;
  }
  boost::system::error_code ec;
  sockets_[target]->send(asio::buffer(bytes.data(), bytes.size()), 0, ec);
  if (ec) {
    ++metrics_.counters.vmc_errors;
  } else {
    ++metrics_.counters.vmc_packets;
  }
}

}  // namespace legik::server
