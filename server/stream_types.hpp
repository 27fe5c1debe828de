#pragma once

// The values the server publishes: what a session describes once (StreamInfo, in `hello`) and
// what one solved frame carries (FrameRecord, in `frame`). Fixed per-frame storage: filling a
// FrameRecord whose chains were sized at start-up allocates nothing.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/marker.hpp"
#include "solver/solve_status.hpp"
#include "solver/types.hpp"

namespace legik::server {

//! Most chains a stream can carry (subscription masks are sized by it): two legs of up to 16
//! subjects.
inline constexpr std::size_t kMaxChains = 32;

//! One published chain, fixed for the session: names in `hello`, joint order of every frame.
struct ChainInfo {
  std::string name;                 //!< "left", "right"
  std::string model;                //!< "thesis", "tracked", "cluster"
  std::string algorithm;            //!< "fabrik", ...
  std::string variant;              //!< "unconstrained", ...
  std::vector<std::string> joints;  //!< published joint names, root -> tip (<= kMaxChainJoints)
  std::vector<std::string> inputs;  //!< markers the solve takes as inputs
  //! The leg model's role of each joint ("origin", "knee", "heel", "toe", "hip", ...): what the
  //! bone model (solver/bone_model.hpp) maps onto bones. Not published.
  std::vector<std::string> roles;
  //! The marker set the chain runs on ("plug-in-gait", "plug-in-gait-no-heel" for the heel-less
  //! hip -> knee -> ankle -> toe chain, "explicit", ...).
  std::string markerset;
  //! The subject (person) the chain belongs to: the label prefix without ':' or the NatNet
  //! marker-set name; "" for the one unnamed subject of an unprefixed recording. Last, so that
  //! aggregate initialisers of the fields above stay valid.
  std::string subject;
};

//! The chain's name qualified by its subject ("A:left"), or the bare name ("left") without one:
//! what `subscribe` and `subscribed` name a chain by.
[[nodiscard]] inline std::string chain_key(const ChainInfo& c) {
  return c.subject.empty() ? c.name : c.subject + ":" + c.name;
}

//! What a subject is doing, as hello and `subjects` announce it.
enum class SubjectState { Calibrating, Tracking, Absent };

[[nodiscard]] constexpr std::string_view to_string(SubjectState s) noexcept {
  switch (s) {
    case SubjectState::Calibrating: return "calibrating";
    case SubjectState::Tracking: return "tracking";
    case SubjectState::Absent: return "absent";
  }
  return "absent";
}

//! One subject of the stream: its chains (indices into StreamInfo::chains, contiguous) and state.
struct SubjectInfo {
  std::string name;                 //!< == ChainInfo::subject of its chains
  std::vector<std::size_t> chains;  //!< indices into StreamInfo::chains
  SubjectState state = SubjectState::Calibrating;
  std::size_t unmatched = 0;        //!< its labels no chain uses (reported, not fatal)
};

//! Where frames come from.
struct SourceInfo {
  std::string kind;     //!< "synthetic", "replay", "natnet"
  std::string name;     //!< human-readable: file name, server address
  double rate_hz = 0.0; //!< frames per second of the source (before any speed factor)
};

//! What `hello` announces; fixed for the lifetime of a session.
struct StreamInfo {
  std::string session;  //!< random id, new per legikd run
  SourceInfo source;
  std::string up = "+z";  //!< "+y" or "+z"
  std::vector<ChainInfo> chains;
  //! Every subject, in the order of its first chain; one (name "") for a single-subject stream.
  std::vector<SubjectInfo> subjects;
};

//! Status of a whole frame, as in the protocol.
enum class FrameStatus { Ok, Degraded, Partial, Invalid };

[[nodiscard]] constexpr std::string_view to_string(FrameStatus s) noexcept {
  switch (s) {
    case FrameStatus::Ok: return "ok";
    case FrameStatus::Degraded: return "degraded";
    case FrameStatus::Partial: return "partial";
    case FrameStatus::Invalid: return "invalid";
  }
  return "invalid";
}

//! Every joint without an orientation (NaN coefficients).
[[nodiscard]] inline JointArray<Quat> no_quats() noexcept {
  JointArray<Quat> q;
  q.fill(Quat(Eigen::Vector4d::Constant(std::numeric_limits<double>::quiet_NaN())));
  return q;
}

//! Every joint without a point (NaN).
[[nodiscard]] inline JointArray<Vec3> no_points() noexcept {
  JointArray<Vec3> p;
  p.fill(Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  return p;
}

//! One chain's solve for one frame. NaN components in `measured` mean "marker not seen".
struct ChainFrame {
  std::size_t joint_count = 0;  //!< == ChainInfo::joints.size()
  JointArray<Vec3> pos{};       //!< solved joint positions, metres, output axes
  JointArray<Vec3> measured{};  //!< measured marker of each joint; NaN = not visible / not a marker
  //! The model's estimate of each joint's marker, which `legik solve` measures its errors from:
  //! the joint itself for the thesis model, the chain's knee moved by the calibrated offset for
  //! the tracked model's knee marker; NaN where the model has none. err_m is measured from this
  //! estimate when there is one, else from `pos`.
  JointArray<Vec3> estimate = no_points();
  //! Orientation of the segment that starts at each joint (output_axes.hpp); NaN = none.
  JointArray<Quat> quat = no_quats();
  SolveStatus status = SolveStatus::InvalidInput;
  bool calibrating = false;     //!< live calibration still collecting (status is InvalidInput)
  std::uint32_t calibration_frames = 0;  //!< while calibrating: fully visible frames collected
  std::uint32_t calibration_needed = 0;  //!< while calibrating: frames the window needs
  int iterations = 0;
  double residual_m = 0.0;
  double solve_us = 0.0;
};

//! Per-stage timestamps, nanoseconds of CLOCK_REALTIME.
struct StageTimes {
  std::int64_t capture_ns = 0;  //!< source's own capture time, else rx_ns
  std::int64_t rx_ns = 0;       //!< frame received (datagram or replay tick)
  std::int64_t solved_ns = 0;   //!< all chains solved
  std::int64_t pub_ns = 0;      //!< serialized for publishing
};

//! One published frame.
struct FrameRecord {
  std::uint64_t seq = 0;           //!< frames published in this session, from 0, gap-free
  std::int64_t source_frame = 0;   //!< the source's own frame number
  FrameStatus status = FrameStatus::Invalid;
  StageTimes t{};
  double solve_us = 0.0;           //!< whole per-frame solve
  double total_us = 0.0;           //!< pub - rx
  std::vector<ChainFrame> chains;  //!< one per StreamInfo::chains, sized once
  std::span<const Marker> markers;  //!< the frame's input markers (stream labels); valid during publish
};

}  // namespace legik::server
