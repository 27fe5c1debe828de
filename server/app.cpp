#include "server/app.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "config/leg_setup.hpp"
#include "legik/version.hpp"
#include "server/leg_solver_setup.hpp"
#include "server/natnet_source.hpp"
#include "server/output_axes.hpp"
#include "server/replay_source.hpp"
#include "server/result_json.hpp"
#include "server/solver_switch.hpp"
#include "server/source_trial.hpp"
#include "server/subject_solver.hpp"

namespace legik::server {
namespace {

tcp::endpoint listen_endpoint(const std::string& text) {
  std::string host;
  unsigned short port = 0;
  split_host_port(text, "--listen", host, port);
  if (host == "localhost") host = "127.0.0.1";
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(host, ec);
  if (ec) throw std::invalid_argument(fmt::format("--listen {}: '{}' is not an IP address", text, host));
  return {address, port};
}

// `rate_hz` (0 = every frame) as "every N-th frame" of the source rate; it must divide it.
std::uint64_t rate_divisor(double rate_hz, double source_rate_hz, const char* path) {
  if (rate_hz <= 0.0) return 1;
  const double ratio = source_rate_hz / rate_hz;
  const double every = std::round(ratio);
  if (!(every >= 1.0) || std::abs(ratio - every) > 1e-6 * ratio) {
    throw std::invalid_argument(fmt::format("{}: {} Hz does not divide the source rate {} Hz into an integer",
                                            path, rate_hz, source_rate_hz));
  }
  return static_cast<std::uint64_t>(every);
}

}  // namespace

std::string new_session_id() {
  std::random_device rd;
  const std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  return fmt::format("{:016x}", v);
}

namespace {

//! Calls `f` for every frame: what the app watches the subjects' states with.
class FrameCallback final : public FramePublisher {
 public:
  explicit FrameCallback(std::function<void()> f) : f_(std::move(f)) {}
  void publish(const FrameRecord&) override { f_(); }

 private:
  std::function<void()> f_;
};

//! Frames of every unsolved chain after which a subject counts as absent: a quarter second.
std::size_t absent_after_frames(double rate_hz) {
  return static_cast<std::size_t>(std::max(1.0, std::round(rate_hz / 4.0)));
}

}  // namespace

// --model auto (the default) picks each subject's model from its own labels (leg_solver_factory);
// a set_algorithm switch picks the same again.
// Subjects the config lists take their name and chain keys from it (config `subjects`).
std::unique_ptr<FrameSolver> App::make_solver(const ChainConfig& chains, const Trial& stream, bool live) {
  SubjectNames names;
  std::map<std::string, ChainConfig> own;
  for (const SubjectConfig& s : config_.subjects) {
    names[s.prefix] = s.name;
    ChainConfig c = s.chains;
    c.solver.deadline_us = chains.solver.deadline_us;
    own[s.name] = std::move(c);
  }
  // NatNet labels are "Set:Marker" by legikd's own naming: even one asset is solved on its
  // unprefixed marker names (joints "LKNE", subject "Set"), as Motive users name them.
  const bool split = config_.source.kind == "natnet";
  return std::make_unique<SubjectSolver>(
      stream, leg_solver_factory(chains, live ? &live_ : nullptr, &resolved_models_, std::move(own)),
      absent_after_frames(stream.rate), std::move(names), split);
}

SubjectSolver& App::subject_solver() noexcept {
  // The switchable solver's current model is always built by make_solver.
  return static_cast<SubjectSolver&>(solver_->current());
}

void App::announce_subjects() {
  const std::vector<SubjectInfo>& now = subject_solver().subjects();
  for (std::size_t i = 0; i < now.size(); ++i) {
    if (i < info_.subjects.size() && info_.subjects[i].state == now[i].state) continue;
    spdlog::info("subject {}: {}", now[i].name.empty() ? "(unnamed)" : now[i].name, to_string(now[i].state));
  }
  info_.subjects = now;
  metrics_.set_subjects(info_);
  ctx_->hello = std::make_shared<const std::string>(hello_message(info_, ctx_->server_name));
  if (nats_) nats_->set_hello(*ctx_->hello);
  ws_.broadcast(std::make_shared<const std::string>(subjects_message(info_)));
}

void App::on_labels_changed(const std::vector<std::string>& labels) {
  stream_labels_.labels = labels;
  record_labels_ = labels;
  const std::size_t added = subject_solver().add_subjects(stream_labels_);
  if (added == 0) return;
  const SubjectSolver& subjects = subject_solver();
  for (std::size_t i = subjects.subjects().size() - added; i < subjects.subjects().size(); ++i) {
    spdlog::info("new subject {}: {}", subjects.subjects()[i].name, subjects.notes()[i]);
  }
  info_.chains = solver_->chains();
  std::vector<SubjectInfo> before = std::move(info_.subjects);
  info_.subjects = subject_solver().subjects();
  metrics_.set_subjects(info_);
  if (natnet_) natnet_->set_marker_labels(labels);
  pipeline_->on_stream_changed(info_);
  info_.subjects = std::move(before);  // announce_subjects logs the new ones
  (void)subject_solver().take_state_change();
  announce_subjects();
  if (recorder_) {
    const std::string& name = subjects.subjects().back().name;
    start_next_recording("with-" + name, "with subject " + name);
  }
}

// A live source first waits for the server's model definitions and rate (its labels); a replay
// source loads or generates its trial. The live source's solver calibrates from the stream.
Trial App::open_source() {
  if (config_.source.kind != "natnet") return make_source_trial(config_.source);
  auto natnet = std::make_unique<NatNetSource>(io_, natnet_client_options(config_.source), metrics_);
  bool interrupted = false;
  signals_.async_wait([&interrupted](boost::system::error_code ec, int) { interrupted = !ec; });
  if (!natnet->wait_ready([&interrupted] { return interrupted; })) {
    throw StartInterrupted("interrupted while waiting for the NatNet server");
  }
  signals_.cancel();
  io_.poll();  // runs the cancelled wait's handler while `interrupted` still exists
  io_.restart();
  Trial trial = natnet->stream_trial();
  info_.source = {"natnet", natnet->name(), natnet->rate_hz()};
  natnet->set_sink([this](const SourceFrame& f) { pipeline_->on_frame(f); });
  if (config_.prewarm_us > 0.0) natnet->set_prewarm({[this](double period_us) { pipeline_->warm(period_us); }, config_.prewarm_us});
  // A new asset (its labels appended) becomes a subject before the first frame that carries it.
  natnet->set_on_labels_changed([this](const std::vector<std::string>& labels) { on_labels_changed(labels); });
  source_ = std::move(natnet);
  return trial;
}

App::App(const ServerConfig& config) : config_(config) {
  // A replay started at speed max is not real time: it solves without a deadline, as `legik
  // solve` does, so its joints equal the offline ones whatever the machine's load.
  const bool max_replay = config_.source.kind != "natnet" && is_max_speed(config_.source.speed);
  config_.chains.solver.deadline_us = max_replay ? 0.0 : leg_solve_deadline_us(config_.budget_us);
  Trial trial = open_source();
  live_.seconds = kDefaultLiveCalibrationSeconds;
  live_.rate_hz = trial.rate;
  live_.source = trial.source;
  if (source_) {
    stream_labels_.labels = trial.labels;
    stream_labels_.rate = trial.rate;
    stream_labels_.source = trial.source;
  }
  // set_algorithm rebuilds every subject's model with the other algorithm/variant, calibrated as
  // the first one was: from the replayed trial (the source owns it by then), or live from the
  // stream (with the subjects found so far).
  solver_ = std::make_unique<SwitchableSolver>(
      [this](const std::string& algorithm, const std::string& variant) {
        ChainConfig chains = config_.chains;
        chains.algorithm = algorithm;
        chains.variant = variant;
        if (replay_ != nullptr) return make_solver(chains, replay_->trial(), false);
        return make_solver(chains, stream_labels_, true);
      },
      make_solver(config_.chains, trial, source_ != nullptr));
  solver_->on_switched([this] { on_algorithm_switched(); });
  AlgorithmControl* algorithms = solver_.get();
  const SubjectSolver& subjects = subject_solver();
  for (std::size_t i = 0; i < subjects.subjects().size(); ++i) {
    const std::string& name = subjects.subjects()[i].name;
    if (name.empty()) {
      spdlog::info("marker set: {}", subjects.notes()[i]);
    } else {
      spdlog::info("subject {}: {}", name, subjects.notes()[i]);
    }
  }
  info_.subjects = subjects.subjects();
  for (const SubjectConfig& s : config_.subjects) {
    const bool found = std::any_of(info_.subjects.begin(), info_.subjects.end(),
                                   [&](const SubjectInfo& i) { return i.name == s.name; });
    if (!found) {
      spdlog::warn("subject {} (labels {}...) is not in the {}", s.name, s.prefix,
                   source_ ? "stream yet: it is added when its asset appears" : "recording");
    }
  }

  info_.session = new_session_id();
  // The synthetic trial and C3D/TRC lab files are Z up, a NatNet stream as --natnet-up says;
  // outputs.up converts at the edge.
  UpAxis source_up = UpAxis::Z;
  if (source_) {
    source_up = parse_up_axis("+" + config_.source.natnet_up).value_or(UpAxis::Y);
  } else {
    info_.source = {config_.source.kind, trial.source, trial.rate};
  }
  const UpAxis output_up = parse_up_axis(config_.outputs.up).value_or(source_up);
  info_.up = std::string(to_string(output_up));
  info_.chains = solver_->chains();
  metrics_.set_subjects(info_);

  pipeline_ = std::make_unique<Pipeline>(
      *solver_, metrics_, PipelineOptions{config_.budget_us, up_rotation(source_up, output_up), config_.prewarm_us});
  subject_watch_ = std::make_unique<FrameCallback>([this] {
    if (subject_solver().take_state_change()) announce_subjects();
  });
  pipeline_->add_publisher(*subject_watch_);
  pipeline_->add_publisher(ws_);
  if (!config_.outputs.udp.empty()) {
    std::vector<udp::endpoint> destinations;
    for (const auto& d : config_.outputs.udp) destinations.push_back(parse_udp_destination(d));
    udp_ = std::make_unique<UdpPublisher>(io_, info_, metrics_, std::move(destinations), config_.outputs.udp_multicast);
    pipeline_->add_publisher(*udp_);
    metrics_.outputs.push_back({"udp", config_.outputs.udp, &metrics_.counters.udp_datagrams, &metrics_.counters.udp_errors});
  }
  if (!config_.outputs.vmc.empty()) {
    vmc_ = std::make_unique<VmcPublisher>(io_, metrics_, info_.chains, up_rotation(output_up, UpAxis::Y),
                                          vmc_targets(config_.outputs.vmc, info_.source.rate_hz),
                                          /*subjects_can_appear=*/source_ != nullptr);
    pipeline_->add_publisher(*vmc_);
    OutputInfo listed{"vmc", {}, &metrics_.counters.vmc_packets, &metrics_.counters.vmc_errors};
    for (const VmcTargetConfig& t : config_.outputs.vmc) listed.targets.push_back(vmc_target(t.target, "vmc"));
    metrics_.outputs.push_back(std::move(listed));
    for (const VmcTargetConfig& t : config_.outputs.vmc) {
      spdlog::info("VMC output to {} ({}, {}, scale {})", vmc_target(t.target, "vmc"),
                   t.bundle ? "bundles" : "plain messages",
                   t.rate_hz > 0.0 ? fmt::format("{} Hz", t.rate_hz) : std::string("every frame"), t.scale);
    }
  }
  if (config_.outputs.natnet.enabled) {
    NatNetOutputStream stream;
    stream.chains = info_.chains;
    stream.labels = trial.labels;
    stream.set_name = config_.outputs.natnet.skeleton_name;
    stream.rate_hz = info_.source.rate_hz;
    stream.to_bone_frame = up_rotation(output_up, UpAxis::Y);
    stream.marker_axes = source_up == UpAxis::Z ? natnet::AxisConversion::ZUpToYUp : natnet::AxisConversion::None;
    natnet_ = std::make_unique<NatNetPublisher>(io_, metrics_, config_.outputs.natnet, std::move(stream));
    pipeline_->add_publisher(*natnet_);
    const NatNetOutputConfig& n = config_.outputs.natnet;
    metrics_.outputs.push_back({"natnet",
                                {fmt::format("{}:{} (data {})", n.local, natnet_->server().command_port(),
                                             natnet_->server().data_port())},
                                &metrics_.counters.natnet_server.packets, &metrics_.counters.natnet_server.send_errors});
    spdlog::info("NatNet server on {}: command port {}, data port {}, NatNet {}, {}, skeleton {} ({} names, {} "
                 "coordinates)",
                 n.local, natnet_->server().command_port(), natnet_->server().data_port(), n.natnet_version,
                 n.multicast_group.empty() ? "unicast" : "multicast " + n.multicast_group, n.skeleton_name,
                 n.naming, n.coordinates);
  }
  const std::vector<std::string> labels = trial.labels;
  if (!source_) {
    auto replay = std::make_unique<ReplaySource>(
        io_, std::move(trial), ReplayOptions{config_.source.speed, config_.source.loop},
        [this](const SourceFrame& f) { pipeline_->on_frame(f); }, metrics_);
    replay->set_ready([this] { return pipeline_->ready_for_next(); });
    replay->set_prewarm(pipeline_->prewarm());
    replay_ = replay.get();
    source_ = std::move(replay);
  }

  ctx_ = std::make_unique<ServerContext>(io_, info_, metrics_, ws_, source_->control());
  ctx_->options.queue_limit = config_.outputs.ws_queue;
  ctx_->options.max_clients = config_.outputs.max_clients;
  ctx_->options.send_buffer = config_.outputs.ws_sndbuf;
  ctx_->options.direct_write = config_.outputs.ws_direct;
  ctx_->options.keepalive = std::chrono::milliseconds(static_cast<long>(config_.outputs.ws_keepalive_s * 1000.0));
  ctx_->options.allowed_origins = config_.outputs.allowed_origins;
  ctx_->options.allowed_hosts = config_.outputs.allowed_hosts;
  ctx_->options.max_http_connections = config_.outputs.max_http_connections;
  ctx_->options.max_http_per_address = config_.outputs.max_http_per_address;
  if (const std::size_t threads = ws_thread_count(config_.outputs.ws_threads); threads > 1) {
    senders_ = std::make_unique<SenderThreads>(threads);
    ctx_->senders = senders_.get();
    ws_.set_writes_inline(false);
    spdlog::info("WebSocket clients on {} sender threads", threads);
  }
  ctx_->server_name = std::string("legikd ") + kVersion;
  ctx_->hello = std::make_shared<const std::string>(hello_message(info_, ctx_->server_name));
  ctx_->source_state = [this] { return source_->state(); };
  ctx_->algorithms = algorithms;
  if (config_.outputs.nats.enabled) {
    const NatsOutputConfig& n = config_.outputs.nats;
    const std::uint64_t every = rate_divisor(n.rate_hz, info_.source.rate_hz, "/outputs/nats/rate_hz");
    const std::string prefix = n.subject_prefix.empty() ? default_nats_prefix(info_.session) : n.subject_prefix;
    nats_ = std::make_unique<NatsPublisher>(info_, metrics_, n, prefix, every, *ctx_->hello);
    pipeline_->add_publisher(*nats_);
    metrics_.outputs.push_back({"nats", {n.url + " " + prefix + ".frame"}, &metrics_.counters.nats_published,
                                &metrics_.counters.nats_errors});
  }
  listener_ = std::make_unique<WsListener>(*ctx_);
  endpoint_ = listener_->open(listen_endpoint(config_.outputs.listen));
  if (!config_.outputs.record.empty()) {
    const double rate = info_.source.rate_hz;
    RecorderOptions options;
    // Speed max is sized as the fastest paced speed (the buffers hold ~2 s of frames at it).
    options.frames_per_second = rate * std::min(config_.source.speed, kMaxSpeedFactor);
    options.marker_rotation = up_rotation(source_up, output_up);
    record_labels_ = labels;
    record_options_ = options;
    recorder_ = std::make_unique<Recorder>(config_.outputs.record, labels, info_.chains, rate, options);
    pipeline_->add_publisher(*recorder_);
    metrics_.outputs.push_back({"recording", {recorder_->path()}, &metrics_.counters.record_frames, &metrics_.counters.record_errors});
    spdlog::info("recording to {} ({} points)", recorder_->path(), recorder_->point_count());
  }
}

App::~App() {
  if (senders_) senders_->stop();
}

int App::run() {
  signals_.async_wait([this](boost::system::error_code ec, int sig) {
    if (ec) return;
    spdlog::info("signal {}: shutting down", sig);
    stop();
  });
  listener_->start();
  source_->start();
  tick_.expires_after(std::chrono::seconds(1));
  tick_.async_wait([this](boost::system::error_code ec) {
    if (!ec) on_tick();
  });
  io_.run();
  if (senders_) senders_->stop();
  if (recorder_) recorder_->finish();
  spdlog::info("stopped: {} frames in, {} published, {} dropped", metrics_.counters.frames_in,
               metrics_.counters.frames_published, metrics_.counters.frames_dropped);
  return 0;
}

void App::on_tick() {
  ctx_->sync_counters();
  metrics_.roll_window();
  ws_.send_stats();
  if (nats_) {
    nats_->update_counters(metrics_.counters);
    const Counters& c = metrics_.counters;
    nats_->publish_stats(stats_message(metrics_, ClientStats{0, c.nats_published, c.nats_dropped}));
  }
  if (recorder_) {
    recorder_->on_tick(metrics_);
  } else {
    metrics_.counters.record_frames = metrics_.counters.record_dropped = metrics_.counters.record_errors = 0;
  }
  // Counters stay cumulative over the recordings an algorithm switch started.
  metrics_.counters.record_frames += record_done_.frames_written;
  metrics_.counters.record_dropped += record_done_.frames_dropped;
  metrics_.counters.record_errors += record_done_.write_errors;
  const double interval = config_.logging.status_interval_s;
  const int every = static_cast<int>(std::max(1.0, std::round(interval)));
  if (interval > 0.0 && ++ticks_since_status_ >= every) {
    spdlog::info("{}", status_line(metrics_, last_status_, every));
    last_status_ = metrics_.counters;
    ticks_since_status_ = 0;
  }
  tick_.expires_at(tick_.expiry() + std::chrono::seconds(1));
  tick_.async_wait([this](boost::system::error_code ec) {
    if (!ec) on_tick();
  });
}

// Frames from now on carry the new names (the writers read info_); new clients get a new hello.
void App::on_algorithm_switched() {
  info_.chains = solver_->chains();
  info_.subjects = subject_solver().subjects();
  metrics_.set_subjects(info_);
  ctx_->hello = std::make_shared<const std::string>(hello_message(info_, ctx_->server_name));
  if (nats_) nats_->set_hello(*ctx_->hello);
  spdlog::info("chains now solved with {} ({})", info_.chains.front().algorithm,
               info_.chains.front().variant);
  if (recorder_) {
    const std::string& algorithm = info_.chains.front().algorithm;
    start_next_recording(algorithm, "solved with " + algorithm);
  }
}

namespace {

//! "session.c3d" -> "session.ccd.c3d" (or "session.ccd-2.c3d", ... when that exists).
std::string next_recording_path(const std::string& first, const std::string& tag) {
  const std::filesystem::path p(first);
  const std::filesystem::path base = p.parent_path() / (p.stem().string() + "." + tag);
  const std::string ext = p.extension().empty() ? std::string(".c3d") : p.extension().string();
  std::string candidate = base.string() + ext;
  for (int k = 2; std::filesystem::exists(candidate) && k < 1000; ++k) {
    candidate = base.string() + "-" + std::to_string(k) + ext;
  }
  return candidate;
}

}  // namespace

// A C3D file's point labels are fixed when it is created: the recording so far is finished
// (a valid file with the old algorithm's labels, or the subjects so far) and the frames from the
// switch on go to a new file "<stem>.<tag>.c3d" whose labels name the new algorithm or subjects.
void App::start_next_recording(const std::string& tag, const std::string& why) {
  recorder_->finish();  // waits for its writer thread: a switch is rare and user-initiated
  recorder_->on_tick(metrics_);
  const RecorderStats done = recorder_->stats();
  record_done_.frames_written += done.frames_written;
  record_done_.frames_dropped += done.frames_dropped;
  record_done_.write_errors += done.write_errors;
  const std::string path = next_recording_path(config_.outputs.record, tag);
  try {
    auto next = std::make_unique<Recorder>(path, record_labels_, info_.chains, info_.source.rate_hz, record_options_);
    pipeline_->replace_publisher(*recorder_, *next);
    spdlog::info("recording {} finished ({} frames); frames {} from now on go to {}", recorder_->path(),
                 done.frames_written, why, path);
    recorder_ = std::move(next);
    ++record_files_;
    for (OutputInfo& o : metrics_.outputs) {
      if (o.kind == "recording") o.targets.push_back(path);
    }
  } catch (const std::exception& e) {
    ++record_done_.write_errors;
    spdlog::error("recording stops at the change to frames {}: {}", why, e.what());
    pipeline_->remove_publisher(*recorder_);
    recorder_.reset();
  }
}

void App::stop() {
  if (stopping_) return;
  stopping_ = true;
  ctx_->stopping = true;
  source_->stop();
  if (natnet_) natnet_->stop();
  if (nats_) nats_->update_counters(metrics_.counters);
  listener_->stop();
  tick_.cancel();
  signals_.cancel();
  ws_.close_all();
  wait_for_sessions(25);
}

// Polls every 20 ms until the close handshakes are done, at most 0.5 s: then stops regardless
// (a client that never answers the close must not hold the process).
void App::wait_for_sessions(int polls_left) {
  if (ctx_->live_sessions == 0 || polls_left <= 0) {
    io_.stop();
    return;
  }
  shutdown_.expires_after(std::chrono::milliseconds(20));
  shutdown_.async_wait([this, polls_left](boost::system::error_code ec) {
    if (!ec) wait_for_sessions(polls_left - 1);
  });
}

}  // namespace legik::server
