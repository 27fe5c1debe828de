#pragma once

// legikd as a NatNet server (`outputs.natnet`, docs/avatar-outputs.md): OptiTrack's clients (the
// NatNet SDK samples, the Unity and MotionBuilder plugins) connect to it as to Motive. It runs the
// one NatNet server of server/natnet_server.hpp; MODELDEF is the source's marker set plus one
// 21-bone humanoid of server/natnet_skeleton.hpp per subject, and every published frame goes out
// as NAT_FRAMEOFDATA: the source's labelled markers and every skeleton's bones, in Motive's axes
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
  std::vector<ChainInfo> chains;        //!< the stream's chains: two legs per subject
  std::vector<std::string> labels;      //!< the source's marker labels (the marker set)
  //! The marker set's name, and the skeleton's of the one unnamed subject (a named subject's
  //! skeleton takes the subject's name).
  std::string set_name = "legik";
  double rate_hz = 0.0;                 //!< answered to FrameRate
  Mat3 to_bone_frame = Mat3::Identity();  //!< published joint positions (output axes) -> +Y up
  natnet::AxisConversion marker_axes = natnet::AxisConversion::None;  //!< source markers -> +Y up
};

//! The server options of a config (throws ConfigError for a bad version).
[[nodiscard]] NatNetServerOptions natnet_server_options(const NatNetOutputConfig& config);

class NatNetPublisher final : public FramePublisher {
 public:
  //! Binds the command and data sockets (throws std::runtime_error naming address and port) and
  //! starts answering commands. One skeleton per subject of the stream's chains (ids 1, 2, ... in
  //! stream order; throws std::invalid_argument for a subject that is not two legs).
  NatNetPublisher(asio::io_context& io, Metrics& metrics, const NatNetOutputConfig& config,
                  NatNetOutputStream stream);
  //! Builds the NatNet frame; encodes it once and sends it to every client (or the group) when
  //! there is one. Allocates only while the frame's shape grows (its vectors keep their capacity).
  void publish(const FrameRecord& frame) override;
  //! A subject was added: its skeleton joins the MODELDEF and the frames (existing skeletons keep
  //! their ids and learnt rest poses); the frames flag the new description. A new subject that
  //! is not two legs is logged and gets no skeleton.
  void on_stream_changed(const StreamInfo& info) override;
  //! The source's labels grew (a new asset's markers appended): the marker set of the next
  //! MODELDEF and of every frame from now on. Until it is called, frames carry the first
  //! labels().size() markers only, as the MODELDEF describes.
  void set_marker_labels(std::vector<std::string> labels);
  void stop() { server_.stop(); }

  [[nodiscard]] const NatNetServer& server() const noexcept { return server_; }
  //! The first subject's skeleton.
  [[nodiscard]] const NatNetSkeleton& skeleton() const noexcept { return skeletons_.front(); }
  [[nodiscard]] const std::vector<NatNetSkeleton>& skeletons() const noexcept { return skeletons_; }
  [[nodiscard]] const natnet::Frame& last_frame() const noexcept { return frame_; }
  //! The MODELDEF as it would be sent now.
  [[nodiscard]] natnet::ModelDef model_def() const;

 private:
  std::optional<natnet::Message> on_request(const std::string& command);
  void write_model_def(std::vector<std::byte>& out);
  //! Adds a skeleton for every subject of `chains` after the first `skeletons_.size()` known.
  void add_skeletons(const std::vector<ChainInfo>& chains, bool started);

  Metrics& metrics_;
  NatNetOutputStream stream_;
  BoneNaming naming_ = BoneNaming::Motive;
  SkeletonCoordinates coordinates_ = SkeletonCoordinates::Local;
  std::size_t subjects_seen_ = 0;        //!< subjects of the chains handled so far
  std::vector<StreamBones> bones_;       //!< per skeleton
  std::vector<NatNetSkeleton> skeletons_;
  NatNetServer server_;
  natnet::Frame frame_;
  std::vector<std::byte> out_;
  std::int64_t first_capture_ns_ = -1;
  int models_changed_frames_ = 0;  //!< frames still to carry kFrameModelsChanged
};

}  // namespace legik::server
