#pragma once

// legikd assembled: source -> pipeline -> WebSocket/UDP/VMC/NatNet/NATS publishers, HTTP, metrics, signals and
// the once-a-second tick, all on one io_context thread (WebSocket clients' writes on the sender
// threads of ws_senders.hpp when outputs.ws_threads > 1).

#include <csignal>
#include <memory>
#include <stdexcept>
#include <string>

#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include "protocol/trial.hpp"
#include "server/frame_solver.hpp"
#include "server/metrics.hpp"
#include "server/natnet_publisher.hpp"
#include "server/nats_publisher.hpp"
#include "server/net.hpp"
#include "server/pipeline.hpp"
#include "server/frame_source.hpp"
#include "server/leg_solver_setup.hpp"
#include "server/leg_tracker_solver.hpp"
#include "server/recorder.hpp"
#include "server/replay_source.hpp"
#include "server/server_config.hpp"
#include "server/server_context.hpp"
#include "server/solver_switch.hpp"
#include "server/subject_solver.hpp"
#include "server/udp_publisher.hpp"
#include "server/vmc_publisher.hpp"
#include "server/ws_listener.hpp"
#include "server/ws_publisher.hpp"
#include "server/ws_senders.hpp"

namespace legik::server {

//! Thrown by App's constructor when SIGINT/SIGTERM arrives while it waits for a live source.
class StartInterrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class App {
 public:
  //! Builds everything and binds the listen address. Throws (ConfigError, FileError,
  //! std::invalid_argument, std::system_error) with a message naming what is wrong.
  explicit App(const ServerConfig& config);
  //! Joins the sender threads before anything they use goes.
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;
  //! The bound HTTP/WebSocket endpoint (the real port when 0 was asked).
  [[nodiscard]] const tcp::endpoint& endpoint() const noexcept { return endpoint_; }
  [[nodiscard]] const StreamInfo& info() const noexcept { return info_; }
  //! Runs until SIGINT/SIGTERM (or stop()); returns the process exit code.
  int run();
  //! Starts a graceful shutdown: close 1001 to clients, stop the source, leave within ~0.5 s.
  void stop();

 private:
  void on_tick();
  void on_algorithm_switched();
  //! Builds the solver of every subject of `stream` (live: calibrating from the stream).
  [[nodiscard]] std::unique_ptr<FrameSolver> make_solver(const ChainConfig& chains, const Trial& stream, bool live);
  [[nodiscard]] SubjectSolver& subject_solver() noexcept;
  //! A subject changed state or was added: hello, every client and the log learn it.
  void announce_subjects();
  //! A live source's labels grew (a new asset): its subjects are added without a restart.
  void on_labels_changed(const std::vector<std::string>& labels);
  void start_next_recording(const std::string& tag, const std::string& why);
  [[nodiscard]] Trial open_source();
  void wait_for_sessions(int polls_left);

  ServerConfig config_;
  // Declared before io_ so it outlives it: sessions destroyed with io_'s pending handlers
  // still update it.
  std::unique_ptr<ServerContext> ctx_;
  // Before io_ and the publishers: the sockets of its sessions (held by io_'s pending handlers
  // and by ws_) belong to its io_contexts. Null with outputs.ws_threads 1.
  std::unique_ptr<SenderThreads> senders_;
  asio::io_context io_;
  Metrics metrics_;
  StreamInfo info_;
  std::unique_ptr<SwitchableSolver> solver_;  //!< over a SubjectSolver
  //! Announces subject state changes after each solve, before the frame's other publishers.
  std::unique_ptr<FramePublisher> subject_watch_;
  WsPublisher ws_{info_, metrics_};
  std::unique_ptr<UdpPublisher> udp_;
  std::unique_ptr<VmcPublisher> vmc_;
  std::unique_ptr<NatNetPublisher> natnet_;
  std::unique_ptr<NatsPublisher> nats_;
  std::unique_ptr<Recorder> recorder_;  //!< --record; created last (its file exists only if legikd starts)
  std::vector<std::string> record_labels_;  //!< the stream's marker labels, for the next recording
  RecorderOptions record_options_;
  RecorderStats record_done_;               //!< figures of the recordings already finished
  int record_files_ = 1;
  std::unique_ptr<Pipeline> pipeline_;
  std::unique_ptr<FrameSource> source_;
  ReplaySource* replay_ = nullptr;  //!< source_ when it is a replay (its trial recalibrates)
  Trial stream_labels_;             //!< a live source's labels and rate (no frames)
  LiveCalibration live_;            //!< how a live source's solver calibrates
  ResolvedModels resolved_models_;  //!< each subject's model, kept by algorithm switches
  std::unique_ptr<WsListener> listener_;
  tcp::endpoint endpoint_;
  asio::signal_set signals_{io_, SIGINT, SIGTERM};
  asio::steady_timer tick_{io_};
  asio::steady_timer shutdown_{io_};
  Counters last_status_{};
  int ticks_since_status_ = 0;
  bool stopping_ = false;
};

//! A random session id (16 hex digits).
[[nodiscard]] std::string new_session_id();

}  // namespace legik::server
