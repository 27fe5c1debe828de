#include "server/natnet_publisher.hpp"

#include <algorithm>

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
      bones_(stream_.chains, stream_.to_bone_frame, "NatNet"),
      skeleton_(config.skeleton_name, 1),
      server_(io, natnet_server_options(config), metrics.counters.natnet_server) {
  skeleton_.set_naming(parse_bone_naming(config.naming).value_or(BoneNaming::Motive));
  skeleton_.set_coordinates(parse_skeleton_coordinates(config.coordinates).value_or(SkeletonCoordinates::Local));
  frame_.skeletons.resize(1);
  server_.on_request([this](const std::string& command) { return on_request(command); });
  server_.on_model_def([this](std::vector<std::byte>& out) { write_model_def(out); });
  server_.on_frame_request([this](std::vector<std::byte>& out) {
    if (nn::encode_frame(frame_, server_.version(), out)) out.clear();
  });
  server_.start();
}

nn::ModelDef NatNetPublisher::model_def() const {
  return natnet_output_model_def(stream_.set_name, stream_.labels, skeleton_);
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
    if (c->naming && *c->naming != skeleton_.naming()) {
      skeleton_.set_naming(*c->naming);
      models_changed_frames_ = kModelsChangedFrames;
    }
    if (c->coordinates) skeleton_.set_coordinates(*c->coordinates);
  }
  return std::nullopt;  // RESPONSE int32 0
}

void NatNetPublisher::publish(const FrameRecord& frame) {
  const BoneFrame& bones = bones_.update(frame);
  if (skeleton_.learn_rest(bones)) models_changed_frames_ = kModelsChangedFrames;
  nn::marker_frame(frame.markers, stream_.set_name, stream_.marker_axes, frame_);
  frame_.skeletons.resize(1);
  skeleton_.fill(bones, frame_.skeletons[0]);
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
