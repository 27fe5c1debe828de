#pragma once

// The live source: NatNetClient frames -> SourceFrames in the stream's label order. The labels
// are "Set:Marker" for every marker set of the model definitions but Motive's "all" (one subject
// per Motive asset), in model-definition order. A later model definition that adds sets appends
// their labels (the others keep their indices; a label whose set went away stays and reads
// missing) and says so through set_on_labels_changed. Each new model definition re-resolves the
// labels to (set, index) once, and frames only copy positions through that map (no allocation,
// no name lookup per marker). Positions stay in metres and in the server's axes (`up` is what
// the config says they are).

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/steady_timer.hpp>

#include "protocol/trial.hpp"
#include "server/frame_source.hpp"
#include "server/metrics.hpp"
#include "server/natnet_client.hpp"
#include "server/net.hpp"
#include "server/server_config.hpp"
#include "server/source_frame.hpp"

namespace legik::server {

//! Client options for a natnet source config: server HOST[:COMMAND_PORT], local interface,
//! unicast or multicast (group, data port). Throws ConfigError for a bad server text.
[[nodiscard]] NatNetClientOptions natnet_client_options(const SourceConfig& source);

//! Seconds of fully visible frames a live source calibrates from when the config names none.
inline constexpr double kDefaultLiveCalibrationSeconds = 3.0;

//! The stream label of marker `marker` of set `set`: "Set:Marker", or the name itself when it
//! already starts with "Set:"; a name Motive prefixed as "Set_Marker" becomes "Set:Marker".
[[nodiscard]] std::string natnet_stream_label(const std::string& set, const std::string& marker);

class NatNetSource final : public FrameSource {
 public:
  using LabelsChanged = std::function<void(const std::vector<std::string>& labels)>;

  //! Opens the client's sockets (std::runtime_error naming the address on failure).
  NatNetSource(asio::io_context& io, NatNetClientOptions options, Metrics& metrics);

  //! Runs `io` until model definitions and enough frames to measure the rate have arrived, or
  //! until `abort()` is true (then returns false). Logs what it waits for every few seconds.
  bool wait_ready(const std::function<bool()>& abort);
  //! The stream as the solver sees it before the first frame: labels, rate, name; no frames.
  [[nodiscard]] Trial stream_trial() const;
  [[nodiscard]] double rate_hz() const noexcept { return rate_hz_; }
  //! "Motive 3.1.0.0 NatNet 3.0 @ 127.0.0.1"
  [[nodiscard]] std::string name() const;
  //! Where frames go from start() on.
  void set_sink(FrameSink sink) { sink_ = std::move(sink); }
  //! Calls `prewarm.warm` lead_for(period) before the next frame is expected: the period is the
  //! frames' mean spacing as received (a smoothed average; a gap over twice it is not counted).
  void set_prewarm(Prewarm prewarm) { prewarm_ = std::move(prewarm); }
  //! Called on the io thread with every label (the earlier ones first, at their indices) when a
  //! model definition adds labels to a non-empty list, before the first frame with the new
  //! labels goes to the sink. Labels added before the call are in stream_trial().
  void set_on_labels_changed(LabelsChanged f) { on_labels_changed_ = std::move(f); }
  [[nodiscard]] const std::vector<std::string>& labels() const noexcept { return labels_; }

  void start() override;
  void stop() noexcept override;
  //! "connecting", "running" (frames within the last second), "waiting" (no frames), "stopped".
  [[nodiscard]] std::string state() const override;
  [[nodiscard]] const NatNetClient& client() const noexcept { return client_; }
  //! Stream labels with no marker in the current model definitions.
  [[nodiscard]] std::size_t unresolved_labels() const noexcept { return unresolved_; }

 private:
  struct Slot {
    std::size_t set = 0;     //!< index of the marker set in the model (and usually the frame)
    std::size_t marker = 0;  //!< position in that set
    bool found = false;
  };
  using Clock = std::chrono::steady_clock;

  void on_frame(const natnet::Frame& frame);
  //! True when the labels grew.
  bool resolve(const natnet::ModelDef& model);
  void fill(const natnet::Frame& frame);
  void note_rate(const natnet::Frame& frame);
  void sync_metrics();
  void schedule_sync();
  //! Arms the dry run (set_prewarm) for the frame expected after this one.
  void schedule_warm();

  asio::io_context& io_;
  Metrics& metrics_;
  std::string server_;
  NatNetClient client_;
  asio::steady_timer sync_timer_;
  asio::steady_timer warm_timer_;
  FrameSink sink_;
  Prewarm prewarm_;
  Clock::time_point last_sink_at_{};
  double period_us_ = 0.0;  //!< smoothed spacing of the frames handed to the sink
  LabelsChanged on_labels_changed_;
  std::vector<std::string> labels_;
  std::vector<std::string> set_names_;  //!< marker-set names of the resolved model, by index
  std::vector<Slot> slots_;             //!< per label
  std::vector<Marker> markers_;         //!< per label, reused every frame
  std::uint64_t resolved_defs_ = 0;     //!< client model_defs count when `slots_` was built
  std::uint64_t seen_infos_ = 0;        //!< client server_infos count at the last frame
  std::uint64_t counted_bad_ = 0;       //!< client bad packets already in the metrics
  std::size_t unresolved_ = 0;
  // Rate measurement while waiting: first and last frame number and timestamp.
  std::optional<std::int32_t> first_number_;
  std::int32_t last_number_ = 0;
  double first_time_ = 0.0;
  double last_time_ = 0.0;
  std::size_t rate_frames_ = 0;
  Clock::time_point first_rx_{};
  Clock::time_point last_frame_at_{};
  double rate_hz_ = 0.0;
  bool running_ = false;
  bool discontinuity_ = true;
};

}  // namespace legik::server
