#pragma once

// VMC output (docs/avatar-outputs.md): the leg bones of solver/bone_model.hpp as OSC over UDP,
// what VSeeFace, EVMC4U, VirtualMotionCapture and other VMC receivers take. Per published frame
// and target: /VMC/Ext/Root/Pos (the avatar root at the origin), /VMC/Ext/Bone/Pos for every
// bone tracked this frame (local position and rotation in Unity axes: left-handed, Y up,
// metres), /VMC/Ext/OK 1 and /VMC/Ext/T, as one bundle (<= kVmcMaxPacket bytes) or as plain
// messages. Untracked bones are not sent (a receiver keeps its own pose for them). A receiver
// drives one avatar: each target sends one subject's legs (VmcTarget::subject; by default the
// stream's first subject).

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "protocol/osc_writer.hpp"
#include "server/metrics.hpp"
#include "server/net.hpp"
#include "server/server_config.hpp"
#include "server/source_frame.hpp"
#include "server/stream_bones.hpp"
#include "solver/bone_model.hpp"

namespace legik::server {

inline constexpr std::size_t kVmcMaxPacket = 1500;

//! Right-handed Y-up (the bone frame) -> Unity: position (x, y, z) -> (-x, y, z).
[[nodiscard]] Vec3 to_unity(const Vec3& p) noexcept;
//! Right-handed Y-up -> Unity: quaternion (x, y, z, w) -> (x, -y, -z, w).
[[nodiscard]] Quat to_unity(const Quat& q) noexcept;

//! One target as the publisher uses it.
struct VmcTarget {
  udp::endpoint to;
  bool bundle = true;
  std::uint64_t every = 1;  //!< send frames whose seq is a multiple of this
  double scale = 1.0;
  std::string subject;  //!< ChainInfo::subject of the legs it sends; "" = the first subject
};

//! Resolves the config's targets against the source rate: `rate_hz` must divide it into an
//! integer (as subscribe's rate_hz does). Throws std::invalid_argument naming the target.
[[nodiscard]] std::vector<VmcTarget> vmc_targets(const std::vector<VmcTargetConfig>& config,
                                                 double source_rate_hz);

class VmcPublisher final : public FramePublisher {
 public:
  //! Index of a target that waits for its subject (VmcPublisher::target_subject).
  static constexpr std::size_t kNoSubject = static_cast<std::size_t>(-1);

  //! `chains` are the stream's (each subject's roles give its bones; throws
  //! std::invalid_argument when a subject's are not two legs with a knee); `to_bone_frame` turns the
  //! published positions into the right-handed Y-up bone frame. A target naming a subject the
  //! stream does not have throws ConfigError (`/outputs/vmc/N/subject`, targets in config order)
  //! unless `subjects_can_appear` (a NatNet source, whose assets can appear later): then it is
  //! logged and the target sends nothing until on_stream_changed brings that subject. One
  //! non-blocking UDP socket per target, connected so that a refusing target (ICMP port
  //! unreachable) shows up as an error on a later send.
  VmcPublisher(asio::io_context& io, Metrics& metrics, const std::vector<ChainInfo>& chains,
               const Mat3& to_bone_frame, std::vector<VmcTarget> targets, bool subjects_can_appear = false);
  //! Never blocks and never allocates; a failed send is counted (legik_vmc_errors_total).
  void publish(const FrameRecord& frame) override;
  //! A subject was added: targets waiting for it start sending its legs.
  void on_stream_changed(const StreamInfo& info) override;

  //! The bones of the first target's subject (its last published frame).
  [[nodiscard]] const BoneFrame& bones() const noexcept;
  //! The subject (index into subjects_of(chains)) target `target` sends; kNoSubject while it waits.
  [[nodiscard]] std::size_t target_subject(std::size_t target) const noexcept { return target_subject_[target]; }
  [[nodiscard]] udp::endpoint local_endpoint(std::size_t target) const {
    return sockets_[target]->local_endpoint();
  }

 private:
  //! Points every waiting target at its subject, if the stream now has it, and builds its bones.
  //! At start (`started` false) a subject that is not two legs throws; later it is logged.
  void resolve_targets(const std::vector<ChainInfo>& chains, bool subjects_can_appear, bool started);
  void send_frame(std::size_t target, const BoneFrame& bones, float time_s);
  void write_bone(std::string_view address, std::string_view name, const Vec3& pos, const Quat& rot,
                  double scale) noexcept;
  void flush(std::size_t target);

  Metrics& metrics_;
  Mat3 to_bone_frame_;
  std::vector<SubjectChains> subjects_;
  std::vector<std::optional<StreamBones>> bones_;  //!< per subject (none: not two legs)
  std::vector<bool> posed_;                        //!< per subject: bones_ updated this frame
  std::vector<VmcTarget> targets_;
  std::vector<std::size_t> target_subject_;        //!< per target: index into subjects_
  std::vector<std::unique_ptr<udp::socket>> sockets_;
  std::array<std::byte, kVmcMaxPacket> buffer_{};
  OscWriter osc_{buffer_};
  std::int64_t start_ns_ = 0;
};

}  // namespace legik::server
