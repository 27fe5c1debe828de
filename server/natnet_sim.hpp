#pragma once

// A Motive emulator on loopback: streams a Trial as NAT_FRAMEOFDATA through the NatNet server of
// server/natnet_server.hpp (the one legikd's NatNet output runs too), which answers the command
// port and sends to every client that connected or to a multicast group on loopback. A recording
// of several named subjects (e.g. from `legik combine`) is served as Motive serves assets: one
// marker set per subject, named after it, plus "all"; scripted appearances and occlusions make
// live scenarios repeatable (they count stream time in frames sent, not wall-clock time).

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/steady_timer.hpp>

#include "protocol/natnet_trial.hpp"
#include "protocol/natnet_types.hpp"
#include "protocol/natnet_version.hpp"
#include "protocol/trial.hpp"
#include "server/natnet_capture.hpp"
#include "server/natnet_server.hpp"

namespace legik::server {

//! `--subject-appears NAME:SECONDS`: the subject's set is absent until SECONDS into the stream.
struct SubjectAppears {
  std::string subject;
  double seconds = 0.0;
};

//! `--subject-vanishes NAME:START:DURATION`: the subject's markers are not seen for DURATION
//! seconds from START.
struct SubjectVanishes {
  std::string subject;
  double start = 0.0;
  double duration = 0.0;
};

//! Parse the option texts; throw std::invalid_argument naming the option and the bad value.
[[nodiscard]] SubjectAppears parse_subject_appears(const std::string& text);
[[nodiscard]] SubjectVanishes parse_subject_vanishes(const std::string& text);

struct NatNetSimOptions {
  std::string recording;                    //!< C3D/TRC file (run_natnet_sim only)
  std::string local_address = "127.0.0.1";  //!< must be a loopback address
  std::uint16_t command_port = natnet::kDefaultCommandPort;  //!< 0 = any free port
  std::uint16_t data_port = natnet::kDefaultDataPort;        //!< 0 = any free port
  std::string multicast_group;              //!< empty = unicast
  double rate = 0.0;                        //!< frames per second; 0 = the trial's rate
  natnet::NatNetVersion version{3, 0};
  std::string up_axis;                      //!< "" = file axes, "y" (from Z-up), "z" (from Y-up)
  bool loop = false;
  std::uint64_t max_frames = 0;             //!< stop after this many frames (0 = no limit)
  std::int64_t first_frame = -1;            //!< number of the first frame; < 0 = the trial's
  std::string ready_file;                   //!< written with "<command port> <data port>\n"
  std::vector<SubjectAppears> appears;      //!< several named subjects only
  std::vector<SubjectVanishes> vanishes;    //!< several named subjects only
};

class NatNetSim {
 public:
  //! Binds both sockets (throws std::runtime_error naming the address on failure or when the
  //! address is not loopback; std::invalid_argument for a scripted subject the trial does not
  //! have). Call start() to serve.
  NatNetSim(boost::asio::io_context& io, Trial trial, const NatNetSimOptions& options);
  //! Replays a capture's frames verbatim with their original timing (options.rate and
  //! options.version are ignored: the capture's own version is served).
  NatNetSim(boost::asio::io_context& io, CapturedStream capture, const NatNetSimOptions& options);

  void start();
  void stop();

  [[nodiscard]] std::uint16_t command_port() const;
  //! The port frames go to in multicast mode, else the data socket's own (source) port.
  [[nodiscard]] std::uint16_t data_port() const;
  [[nodiscard]] std::uint64_t frames_sent() const noexcept { return frames_sent_; }
  [[nodiscard]] std::size_t client_count() const noexcept { return server_.client_count(); }
  //! The command port's counters (bad requests are ignored, as Motive does).
  [[nodiscard]] const NatNetServerStats& stats() const noexcept { return stats_; }
  [[nodiscard]] bool finished() const noexcept { return finished_; }
  //! The marker set of a trial without named subjects.
  [[nodiscard]] const std::string& set_name() const noexcept { return set_name_; }
  //! One per named subject (empty for a trial without them), and each set's state now.
  [[nodiscard]] const std::vector<natnet::SubjectMarkerSet>& subject_sets() const noexcept { return sets_; }
  [[nodiscard]] const std::vector<natnet::SetState>& set_states() const noexcept { return states_; }

 private:
  [[nodiscard]] std::optional<natnet::Message> handle_request(const std::string& command);
  void write_model_def(std::vector<std::byte>& out) const;
  void schedule_frame();
  void send_frame();
  void build_frame();
  bool script_subjects();
  [[nodiscard]] std::uint64_t stream_frame(double seconds) const;
  [[nodiscard]] std::chrono::nanoseconds next_period() const;

  Trial trial_;
  std::optional<CapturedStream> capture_;
  NatNetSimOptions options_;
  natnet::AxisConversion axes_ = natnet::AxisConversion::None;
  std::string set_name_;
  std::vector<natnet::SubjectMarkerSet> sets_;
  std::vector<natnet::SetState> states_;  //!< per set, for the frame being built
  struct Vanish {
    std::size_t set = 0;
    std::uint64_t from = 0;  //!< stream frames [from, to)
    std::uint64_t to = 0;
  };
  std::vector<std::uint64_t> appear_at_;  //!< per set: the stream frame it appears at
  std::vector<Vanish> vanish_;
  NatNetServerStats stats_;
  NatNetServer server_;
  boost::asio::steady_timer timer_;
  std::chrono::steady_clock::time_point start_time_;
  std::chrono::steady_clock::time_point next_frame_;
  std::chrono::nanoseconds period_{};
  natnet::Frame frame_;
  std::vector<std::byte> out_;
  std::size_t trial_index_ = 0;
  std::int64_t frame_number_ = 0;
  std::int64_t first_number_ = 0;
  std::uint64_t frames_sent_ = 0;
  bool paused_ = false;
  bool bitstream_changed_ = false;
  bool finished_ = false;
};

//! Loads the recording (C3D/TRC, or a payload TSV to replay verbatim), serves it until it ends (without --loop), --max-frames is reached or
//! SIGINT/SIGTERM; returns the process exit code.
int run_natnet_sim(const NatNetSimOptions& options);

}  // namespace legik::server
