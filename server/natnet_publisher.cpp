#include "server/natnet_publisher.hpp"

#include <algorithm>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "config/config_error.hpp"
#include "legik/version.hpp"
#include "protocol/natnet_encoder.hpp"

namespace legik::server {
namespace {

namespace nn = natnet;

// How long a description change is flagged at most when no client asks for the new MODELDEF.
constexpr int kModelsChangedFrames = 100;

}  // namespace

NatNetServerOptions natnet_server_options(const NatNetOutputConfig& c) {
  NatNetServerOptions o;
  o.local_address = c.local;
  o.allow_remote = c.allow_remote;
  o.command_port = static_cast<std::uint16_t>(c.command_port);
  o.data_port = static_cast<std::uint16_t>(c.data_port);
  o.multicast_group = c.multicast_group;
  const auto v = nn::NatNetVersion::parse(c.natnet_version);
  if (!v || !nn::is_supported(*v) || v->major < 3) {
    throw ConfigError("/outputs/natnet/natnet_version", "\"" + c.natnet_version + "\": expected 3.0 .. 4.2");
  }
  o.version = *v;
  const auto app = nn::NatNetVersion::parse(kVersion).value_or(nn::NatNetVersion{0, 0});
  o.app = nn::Sender{"legikd", {app.major, app.minor, 0, 0}, {}};
  o.client_timeout = std::chrono::milliseconds(static_cast<std::int64_t>(c.client_timeout_s * 1000.0));
  return o;
}

NatNetPublisher::NatNetPublisher(asio::io_context& io, Metrics& metrics, const NatNetOutputConfig& config,
                                 NatNetOutputStream stream)
    : metrics_(metrics),
      stream_(std::move(stream)),
      naming_(parse_bone_naming(config.naming).value_or(BoneNaming::Motive)),
      coordinates_(parse_skeleton_coordinates(config.coordinates).value_or(SkeletonCoordinates::Local)),
      server_(io, natnet_server_options(config), metrics.counters.natnet_server) {
  add_skeletons(stream_.chains, false);
  server_.on_request([this](const std::string& command) { return on_request(command); });
  server_.on_model_def([this](std::vector<std::byte>& out) { write_model_def(out); });
  server_.on_frame_request([this](std::vector<std::byte>& out) {
    if (nn::encode_frame(frame_, server_.version(), out)) out.clear();
  });
  server_.start();
}

// Skeleton ids follow the subjects' order (1, 2, ...); a named subject's skeleton is named after
// it, the unnamed one's after the marker set (skeleton_name).
void NatNetPublisher::add_skeletons(const std::vector<ChainInfo>& chains, bool started) {
  const std::vector<SubjectChains> subjects = subjects_of(chains);
  if (!started && subjects.empty()) {
    throw std::invalid_argument("NatNet output: needs the two leg chains, the stream has 0");
  }
  for (std::size_t k = subjects_seen_; k < subjects.size(); ++k) {
    const SubjectChains& s = subjects[k];
    try {
      bones_.emplace_back(chains, s, stream_.to_bone_frame, "NatNet");
    } catch (const std::invalid_argument& e) {
      if (!started) throw;
      spdlog::error("{}; it gets no skeleton", e.what());
      continue;
    }
    skeletons_.emplace_back(s.name.empty() ? stream_.set_name : s.name, static_cast<std::int32_t>(k + 1));
    skeletons_.back().set_naming(naming_);
    skeletons_.back().set_coordinates(coordinates_);
    if (started) spdlog::info("NatNet output: skeleton {} (id {}) added", skeletons_.back().name(), k + 1);
  }
  subjects_seen_ = std::max(subjects_seen_, subjects.size());
  frame_.skeletons.resize(skeletons_.size());
}

void NatNetPublisher::on_stream_changed(const StreamInfo& info) {
  const std::size_t before = skeletons_.size();
  add_skeletons(info.chains, true);
  if (skeletons_.size() != before) models_changed_frames_ = kModelsChangedFrames;
}

void NatNetPublisher::set_marker_labels(std::vector<std::string> labels) {
  if (labels == stream_.labels) return;
  stream_.labels = std::move(labels);
  models_changed_frames_ = kModelsChangedFrames;
}

nn::ModelDef NatNetPublisher::model_def() const {
  return natnet_output_model_def(stream_.set_name, stream_.labels, skeletons_);
}

void NatNetPublisher::write_model_def(std::vector<std::byte>& out) {
  if (nn::encode_model_def(model_def(), server_.version(), out)) {
    out.clear();
    ++metrics_.counters.natnet_server.send_errors;
    return;
  }
  models_changed_frames_ = 0;
}

std::optional<nn::Message> NatNetPublisher::on_request(const std::string& command) {
  if (command == "FrameRate") return nn::Response::from_float(static_cast<float>(stream_.rate_hz));
  if (const auto c = parse_skeleton_command(command)) {
    if (c->naming && *c->naming != naming_) {
      naming_ = *c->naming;
      for (NatNetSkeleton& s : skeletons_) s.set_naming(naming_);
      models_changed_frames_ = kModelsChangedFrames;
    }
    if (c->coordinates) {
      coordinates_ = *c->coordinates;
      for (NatNetSkeleton& s : skeletons_) s.set_coordinates(coordinates_);
    }
  }
  return std::nullopt;  // RESPONSE int32 0
}

void NatNetPublisher::publish(const FrameRecord& frame) {
  for (std::size_t k = 0; k < skeletons_.size(); ++k) {
    const BoneFrame& bones = bones_[k].update(frame);
    if (skeletons_[k].learn_rest(bones)) models_changed_frames_ = kModelsChangedFrames;
    skeletons_[k].fill(bones, frame_.skeletons[k]);
  }
  // The markers the MODELDEF's marker set describes (a grown source's new ones once
  // set_marker_labels names them).
  nn::marker_frame(frame.markers.first(std::min(frame.markers.size(), stream_.labels.size())), stream_.set_name,
                   stream_.marker_axes, frame_);
  if (first_capture_ns_ < 0) first_capture_ns_ = frame.t.capture_ns;
  frame_.frame_number = static_cast<std::int32_t>(frame.source_frame);
  frame_.timestamp = static_cast<double>(frame.t.capture_ns - first_capture_ns_) * 1e-9;
  // Hi-res stamps in server ticks (ns): capture and receive times as ages before now, so that a
  // client's latency figures (transmit - received, transmit - mid-exposure) are legikd's.
  const std::uint64_t now = server_.ticks();
  const std::int64_t wall = realtime_ns();
  const auto before_now = [&](std::int64_t ns) {
    const auto age = static_cast<std::uint64_t>(std::max<std::int64_t>(0, wall - ns));
    return now - std::min(now, age);
  };
  frame_.camera_mid_exposure = before_now(frame.t.capture_ns);
  frame_.camera_data_received = before_now(frame.t.rx_ns);
  frame_.transmit = now;
  frame_.params = models_changed_frames_ > 0 ? nn::kFrameModelsChanged : std::int16_t{0};
  if (server_.client_count() == 0 && !server_.multicast()) return;  // kept for REQUEST_FRAMEOFDATA
  if (models_changed_frames_ > 0) --models_changed_frames_;
  if (nn::encode_frame(frame_, server_.version(), out_)) {
    ++metrics_.counters.natnet_server.send_errors;
    return;
  }
  server_.send_frame(out_);
}

}  // namespace legik::server
