#include "server/natnet_source.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>


namespace legik::server {
namespace {

namespace nn = natnet;

constexpr std::size_t kRateFrames = 20;           // frames that measure the rate before start
constexpr auto kSyncInterval = std::chrono::milliseconds(100);
constexpr auto kWaitLog = std::chrono::seconds(3);
constexpr auto kRunningWindow = std::chrono::seconds(1);

//! Motive's set with every labeled marker repeats the named sets' markers: not a source of labels.
bool is_all_set(const std::string& name) { return name == "all" || name == "All"; }

Marker to_marker(const nn::Vec3f& v) noexcept {
  // Non-finite = not seen (our emulator); Motive leaves an unseen member at the origin.
  if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z))) return Marker::missing();
  if (v.x == 0.0F && v.y == 0.0F && v.z == 0.0F) return Marker::missing();
  return {static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z)};
}

}  // namespace

std::string natnet_stream_label(const std::string& set, const std::string& marker) {
  const bool prefixed = marker.size() > set.size() && marker.compare(0, set.size(), set) == 0;
  if (prefixed && marker[set.size()] == ':') return marker;
  if (prefixed && marker[set.size()] == '_') return set + ":" + marker.substr(set.size() + 1);
  return set + ":" + marker;
}

NatNetClientOptions natnet_client_options(const SourceConfig& source) {
  NatNetClientOptions o;
  o.server_address = source.natnet_server;
  if (source.natnet_server.find(':') != std::string::npos) {
    unsigned short port = 0;
    split_host_port(source.natnet_server, "/source/natnet/server", o.server_address, port);
    o.command_port = port;
  }
  o.local_address = source.natnet_local;
  o.multicast = !source.natnet_unicast;
  o.multicast_group = source.natnet_multicast_group;
  o.data_port = static_cast<std::uint16_t>(source.natnet_data_port);
  return o;
}

NatNetSource::NatNetSource(asio::io_context& io, NatNetClientOptions options, Metrics& metrics)
    : io_(io),
      metrics_(metrics),
      server_(options.server_address),
      client_(io, std::move(options), [this](const nn::Frame& f) { on_frame(f); }),
      sync_timer_(io), warm_timer_(io) {}

std::string NatNetSource::name() const {
  const auto& s = client_.server_info().sender;
  return fmt::format("{} {}.{}.{}.{} NatNet {} @ {}", s.name.empty() ? "NatNet server" : s.name,
                     s.app_version[0], s.app_version[1], s.app_version[2], s.app_version[3],
                     client_.version().to_string(), server_);
}

bool NatNetSource::wait_ready(const std::function<bool()>& abort) {
  client_.start();
  schedule_sync();
  spdlog::info("natnet: command socket port {}, data socket port {}, server {}: waiting",
               client_.command_local_port(), client_.data_local_port(), server_);
  auto next_log = Clock::now() + kWaitLog;
  while (labels_.empty() || rate_hz_ <= 0.0) {
    if (abort()) return false;
    io_.run_one_for(std::chrono::milliseconds(100));
    if (Clock::now() >= next_log) {
      next_log += kWaitLog;
      const auto& st = client_.stats();
      spdlog::info("natnet: waiting for {} (server infos {}, model definitions {}, frames {}){}",
                   server_, st.server_infos, st.model_defs, st.frames,
                   st.model_defs > 0 && labels_.empty()
                       ? ": the model definitions name no markers (no marker set besides 'all')"
                       : "");
    }
  }
  spdlog::info("natnet: {} at {:.1f} Hz, {} labels from the model definitions", name(), rate_hz_,
               labels_.size());
  return true;
}

Trial NatNetSource::stream_trial() const {
  Trial t;
  t.source = "natnet " + server_;
  t.format = "natnet";
  t.labels = labels_;
  t.rate = rate_hz_;
  t.units = "m";
  return t;
}

void NatNetSource::start() { running_ = true; }

void NatNetSource::stop() noexcept {
  running_ = false;
  sync_timer_.cancel();
  warm_timer_.cancel();
  client_.stop();
}

std::string NatNetSource::state() const {
  if (!running_) return "stopped";
  if (!client_.connected()) return "connecting";
  return Clock::now() - last_frame_at_ < kRunningWindow ? "running" : "waiting";
}

// Once per model definition: every stream label to (set, position); new labels are appended.
bool NatNetSource::resolve(const nn::ModelDef& model) {
  std::vector<std::pair<std::size_t, std::size_t>> where;
  std::vector<std::string> names;
  set_names_.clear();
  for (const auto& d : model.descriptions) {
    const auto* set = std::get_if<nn::MarkerSetDesc>(&d);
    if (set == nullptr) continue;
    set_names_.push_back(set->name);
    if (is_all_set(set->name)) continue;
    for (std::size_t k = 0; k < set->markers.size(); ++k) {
      names.push_back(natnet_stream_label(set->name, set->markers[k]));
      where.emplace_back(set_names_.size() - 1, k);
    }
  }
  const std::size_t before = labels_.size();
  for (const std::string& name : names) {
    if (std::find(labels_.begin(), labels_.end(), name) == labels_.end()) labels_.push_back(name);
  }
  slots_.assign(labels_.size(), Slot{});
  markers_.assign(labels_.size(), Marker::missing());
  unresolved_ = 0;
  for (std::size_t i = 0; i < labels_.size(); ++i) {
    // Exact names only: "A:LKNE" and "B:LKNE" are the same marker of two people.
    const auto k = static_cast<std::size_t>(std::find(names.begin(), names.end(), labels_[i]) - names.begin());
    if (k == names.size()) {
      ++unresolved_;
      continue;
    }
    slots_[i] = {where[k].first, where[k].second, true};
  }
  resolved_defs_ = client_.stats().model_defs;
  if (before > 0 && labels_.size() > before) {
    spdlog::info("natnet: the new model definitions add {} labels (now {})", labels_.size() - before,
                 labels_.size());
  }
  if (unresolved_ > 0) {
    spdlog::warn("natnet: {} of {} stream labels are not in the new model definitions (reported missing)",
                 unresolved_, labels_.size());
  } else {
    spdlog::info("natnet: model definitions resolved ({} marker sets, {} labels)", set_names_.size(),
                 labels_.size());
  }
  return before > 0 && labels_.size() > before;
}

void NatNetSource::fill(const nn::Frame& frame) {
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const Slot& s = slots_[i];
    markers_[i] = Marker::missing();
    if (!s.found) continue;
    const nn::MarkerSetData* set = nullptr;
    if (s.set < frame.marker_sets.size() && frame.marker_sets[s.set].name == set_names_[s.set]) {
      set = &frame.marker_sets[s.set];
    } else {
      for (const auto& candidate : frame.marker_sets) {
        if (candidate.name == set_names_[s.set]) set = &candidate;
      }
    }
    if (set != nullptr && s.marker < set->markers.size()) markers_[i] = to_marker(set->markers[s.marker]);
  }
}

void NatNetSource::note_rate(const nn::Frame& frame) {
  const auto now = Clock::now();
  if (!first_number_) {
    first_number_ = frame.frame_number;
    first_time_ = frame.timestamp;
    first_rx_ = now;
  }
  last_number_ = frame.frame_number;
  last_time_ = frame.timestamp;
  if (++rate_frames_ < kRateFrames) return;
  const double span = last_time_ - first_time_;
  const double frames = static_cast<double>(last_number_) - static_cast<double>(*first_number_);
  double rate = span > 0.0 && frames > 0.0 ? frames / span : 0.0;
  if (!(rate >= 1.0 && rate <= 10000.0)) {
    // No usable source timestamps: the receive clock over the same frames.
    const double rx = std::chrono::duration<double>(now - first_rx_).count();
    rate = rx > 0.0 ? static_cast<double>(rate_frames_ - 1) / rx : 0.0;
  }
  rate_hz_ = std::round(rate * 1000.0) / 1000.0;
}

void NatNetSource::on_frame(const nn::Frame& frame) {
  sync_metrics();
  last_frame_at_ = Clock::now();
  if (client_.has_model() && client_.stats().model_defs != resolved_defs_ && resolve(client_.model()) &&
      on_labels_changed_) {
    on_labels_changed_(labels_);
  }
  if (!running_) {
    if (!labels_.empty()) note_rate(frame);
    return;
  }
  if (!sink_ || client_.awaiting_model() || slots_.empty()) return;
  if (client_.stats().server_infos != seen_infos_) {
    seen_infos_ = client_.stats().server_infos;
    discontinuity_ = true;  // a new handshake: warm starts belong to the old stream
    if (seen_infos_ > 1) spdlog::info("natnet: handshake again: {}", name());
  }
  fill(frame);
  SourceFrame f;
  f.markers = markers_;
  f.source_frame = frame.frame_number;
  f.rx_ns = realtime_ns();
  f.capture_ns = f.rx_ns;
  f.discontinuity = discontinuity_;
  discontinuity_ = false;
  sink_(f);
  schedule_warm();
}

void NatNetSource::schedule_warm() {
  if (!prewarm_.warm) return;
  const auto now = Clock::now();
  if (last_sink_at_ != Clock::time_point{}) {
    const double gap = std::chrono::duration<double, std::micro>(now - last_sink_at_).count();
    if (period_us_ <= 0.0) {
      period_us_ = gap;
    } else if (gap < 2.0 * period_us_) {
      period_us_ += 0.1 * (gap - period_us_);
    }
  }
  last_sink_at_ = now;
  const double lead = prewarm_.lead_for(period_us_);
  if (lead <= 0.0) return;
  warm_timer_.expires_at(now + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double, std::micro>(period_us_ - lead)));
  warm_timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec && running_) prewarm_.warm(period_us_);
  });
}

void NatNetSource::sync_metrics() {
  const auto& st = client_.stats();
  const std::uint64_t bad = client_.bad_packets();
  metrics_.counters.malformed_input += bad - counted_bad_;
  metrics_.counters.natnet_malformed = bad;
  // The sockets are closed on stop; keep the last figure rather than dropping to 0.
  metrics_.counters.natnet_kernel_drops = std::max(metrics_.counters.natnet_kernel_drops, client_.kernel_drops());
  metrics_.counters.natnet_handshakes = st.server_infos;
  metrics_.counters.natnet_model_defs = st.model_defs;
  counted_bad_ = bad;
}

void NatNetSource::schedule_sync() {
  sync_timer_.expires_after(kSyncInterval);
  sync_timer_.async_wait([this](boost::system::error_code ec) {
    if (ec) return;
    sync_metrics();
    schedule_sync();
  });
}

}  // namespace legik::server
