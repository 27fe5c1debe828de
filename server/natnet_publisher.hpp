#pragma once

// legikd as a NatNet server (`outputs.natnet`, docs/avatar-outputs.md): OptiTrack's clients (the
// NatNet SDK samples, the Unity and MotionBuilder plugins) connect to it as to Motive. It runs the
// one NatNet server of server/natnet_server.hpp; MODELDEF is the source's marker set plus the
// 21-bone humanoid of server/natnet_skeleton.hpp, and every published frame goes out as
// NAT_FRAMEOFDATA: the source's labelled markers and the skeleton's bones, in Motive's axes
// (right-handed, +Y up, metres). Text commands get RESPONSE int32 0 (FrameRate: the rate as f32);
// `SetProperty,,Bone Naming Convention,N` and `SetProperty,,Skeleton Coordinates,true|false` apply
// at once (a naming change sets the frames' "tracked models changed" bit until the next MODELDEF).

#include <cstdint>
#include <string>
#include <vector>

#include "protocol/natnet_frame.hpp"
#include "protocol/natnet_trial.hpp"
#include "server/metrics.hpp"
#include "server/natnet_server.hpp"
#include "server/natnet_skeleton.hpp"
#include "server/net.hpp"
#include "server/server_config.hpp"
#include "server/source_frame.hpp"
#include "server/stream_bones.hpp"

namespace legik::server {

//! What the NatNet output serves besides its config.
struct NatNetOutputStream {
  std::vector<ChainInfo> chains;        //!< the stream's two leg chains
  std::vector<std::string> labels;      //!< the source's marker labels (the marker set)
  std::string set_name = "legik";       //!< the marker set's name
  double rate_hz = 0.0;                 //!< answered to FrameRate
  Mat3 to_bone_frame = Mat3::Identity();  //!< published joint positions (output axes) -> +Y up
  natnet::AxisConversion marker_axes = natnet::AxisConversion::None;  //!< source markers -> +Y up
};

//! The server options of a config (throws ConfigError for a bad version).
[[nodiscard]] NatNetServerOptions natnet_server_options(const NatNetOutputConfig& config);

class NatNetPublisher final : public FramePublisher {
 public:
  //! Binds the command and data sockets (throws std::runtime_error naming address and port) and
  //! starts answering commands.
  NatNetPublisher(asio::io_context& io, Metrics& metrics, const NatNetOutputConfig& config,
                  NatNetOutputStream stream);
  //! Builds the NatNet frame; encodes it once and sends it to every client (or the group) when
  //! there is one. Allocates only while the frame's shape grows (its vectors keep their capacity).
  void publish(const FrameRecord& frame) override;
  void stop() { server_.stop(); }

  [[nodiscard]] const NatNetServer& server() const noexcept { return server_; }
  [[nodiscard]] const NatNetSkeleton& skeleton() const noexcept { return skeleton_; }
  [[nodiscard]] const natnet::Frame& last_frame() const noexcept { return frame_; }
  //! The MODELDEF as it would be sent now.
  [[nodiscard]] natnet::ModelDef model_def() const;

 private:
  std::optional<natnet::Message> on_request(const std::string& command);
  void write_model_def(std::vector<std::byte>& out);

  Metrics& metrics_;
  NatNetOutputStream stream_;
  StreamBones bones_;
  NatNetSkeleton skeleton_;
  NatNetServer server_;
  natnet::Frame frame_;
  std::vector<std::byte> out_;
  std::int64_t first_capture_ns_ = -1;
  int models_changed_frames_ = 0;  //!< frames still to carry kFrameModelsChanged
};

}  // namespace legik::server
