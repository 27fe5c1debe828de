#include "server/natnet_sim.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include <boost/asio/signal_set.hpp>

#include "protocol/natnet_encoder.hpp"
#include "solver/synthetic_trial.hpp"

namespace legik::server {
namespace {

namespace asio = boost::asio;
namespace nn = natnet;

// The emulator serves loopback only (NatNetServer allows more when asked; natnet-sim never asks).
NatNetServerOptions server_options(const NatNetSimOptions& o) {
  NatNetServerOptions s;
  s.local_address = o.local_address;
  s.command_port = o.command_port;
  s.data_port = o.data_port;
  s.multicast_group = o.multicast_group;
  s.version = o.version;
  s.app = nn::Sender{"Motive", {3, 1, 0, 0}, {}};
  return s;
}

nn::AxisConversion axes_from(const std::string& up_axis) {
  if (up_axis.empty()) return nn::AxisConversion::None;
  if (up_axis == "y") return nn::AxisConversion::ZUpToYUp;
  if (up_axis == "z") return nn::AxisConversion::YUpToZUp;
  throw std::runtime_error("--up-axis " + up_axis + ": expected y or z");
}

//! "Bitstream,M.m[.r]" → the version, when it is one we can stream.
std::optional<nn::NatNetVersion> bitstream_request(const std::string& command) {
  static const std::string kPrefix = "Bitstream,";
  if (command.rfind(kPrefix, 0) != 0) return std::nullopt;
  const auto v = nn::NatNetVersion::parse(command.substr(kPrefix.size()));
  if (!v || !nn::is_supported(*v)) return std::nullopt;
  return v;
}

//! A stand-in Trial for a capture: it gives the frame count and rate the emulator paces by.
Trial capture_trial(const CapturedStream& capture) {
  Trial t;
  t.source = "capture.tsv";
  t.labels = {"capture"};
  t.frame_count = capture.frames.size();
  t.markers.assign(t.frame_count, Marker::missing());
  const double span = capture.times.back() - capture.times.front();
  t.rate = capture.frames.size() > 1 && span > 0.0
               ? static_cast<double>(capture.frames.size() - 1) / span
               : 100.0;
  return t;
}

//! A number of seconds >= 0 in an option value, else std::invalid_argument naming both.
double seconds_in(const std::string& option, const std::string& value, const std::string& text,
                  const char* what) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) {
    throw std::invalid_argument(fmt::format("{} '{}': {} '{}' is not a number of seconds", option, value, what, text));
  }
  if (!(v >= 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(fmt::format("{} '{}': {} must be 0 or more", option, value, what));
  }
  return v;
}

//! The index of the set named `subject`, else std::invalid_argument naming the subjects there are.
std::size_t set_of(const std::vector<nn::SubjectMarkerSet>& sets, const std::string& option,
                   const std::string& subject) {
  for (std::size_t s = 0; s < sets.size(); ++s) {
    if (sets[s].name == subject) return s;
  }
  if (sets.empty()) {
    throw std::invalid_argument(fmt::format(
        "{} {}: the recording has no named subjects (no label carries a Name: prefix)", option, subject));
  }
  std::string names;
  for (const auto& set : sets) names += (names.empty() ? "" : ", ") + set.name;
  throw std::invalid_argument(fmt::format("{} {}: no such subject in the recording (its subjects: {})",
                                          option, subject, names));
}

}  // namespace

SubjectAppears parse_subject_appears(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw std::invalid_argument("--subject-appears '" + text + "': expected NAME:SECONDS (e.g. B:2.5)");
  }
  return {text.substr(0, colon), seconds_in("--subject-appears", text, text.substr(colon + 1), "SECONDS")};
}

SubjectVanishes parse_subject_vanishes(const std::string& text) {
  const auto second = text.rfind(':');
  const auto first = second == std::string::npos || second == 0 ? std::string::npos : text.rfind(':', second - 1);
  if (first == std::string::npos || first == 0) {
    throw std::invalid_argument("--subject-vanishes '" + text +
                                "': expected NAME:START:DURATION (e.g. B:4:2)");
  }
  SubjectVanishes v{text.substr(0, first),
                    seconds_in("--subject-vanishes", text, text.substr(first + 1, second - first - 1), "START"),
                    seconds_in("--subject-vanishes", text, text.substr(second + 1), "DURATION")};
  if (!(v.duration > 0.0)) {
    throw std::invalid_argument("--subject-vanishes '" + text + "': DURATION must be more than 0 seconds");
  }
  return v;
}

NatNetSim::NatNetSim(asio::io_context& io, CapturedStream capture,
                     const NatNetSimOptions& options)
    : NatNetSim(io, capture_trial(capture), [&] {
        NatNetSimOptions o = options;
        o.rate = 0.0;
        o.version = capture.version;
        return o;
      }()) {
  capture_ = std::move(capture);
}

NatNetSim::NatNetSim(asio::io_context& io, Trial trial, const NatNetSimOptions& options)
    : trial_(std::move(trial)),
      options_(options),
      axes_(axes_from(options.up_axis)),
      set_name_(std::filesystem::path(trial_.source).stem().string()),
      sets_(nn::subject_marker_sets(trial_)),
      server_(io, server_options(options), stats_),
      timer_(io) {
  if (set_name_.empty()) set_name_ = "trial";
  if (trial_.frame_count == 0 || trial_.labels.empty()) {
    throw std::runtime_error(trial_.source + ": no frames or no markers to stream");
  }
  const double rate = options_.rate > 0.0 ? options_.rate : trial_.rate;
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    throw std::runtime_error(trial_.source + ": no frame rate (give --rate)");
  }
  period_ = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate));
  appear_at_.assign(sets_.size(), 0);
  for (const SubjectAppears& a : options_.appears) {
    appear_at_[set_of(sets_, "--subject-appears", a.subject)] = stream_frame(a.seconds);
  }
  for (const SubjectVanishes& v : options_.vanishes) {
    vanish_.push_back({set_of(sets_, "--subject-vanishes", v.subject), stream_frame(v.start),
                       stream_frame(v.start + v.duration)});
  }
  states_.assign(sets_.size(), nn::SetState::Visible);
  (void)script_subjects();  // the states of the first frame (and of the first MODELDEF)
  server_.on_request([this](const std::string& command) { return handle_request(command); });
  server_.on_model_def([this](std::vector<std::byte>& out) { write_model_def(out); });
  server_.on_frame_request([this](std::vector<std::byte>& out) {
    if (nn::encode_frame(frame_, server_.version(), out)) out.clear();
  });
  first_number_ = options_.first_frame >= 0 ? options_.first_frame : trial_.first_frame;
  frame_number_ = first_number_;
  build_frame();
  if (auto ec = nn::encode_frame(frame_, options_.version, out_)) {
    throw std::runtime_error(trial_.source + ": cannot stream as NatNet: " + ec.message());
  }
}

std::uint16_t NatNetSim::command_port() const { return server_.command_port(); }
std::uint16_t NatNetSim::data_port() const { return server_.data_port(); }

void NatNetSim::start() {
  start_time_ = std::chrono::steady_clock::now();
  next_frame_ = start_time_;
  server_.start();
  schedule_frame();
}

void NatNetSim::stop() {
  finished_ = true;
  timer_.cancel();
  server_.stop();
}

void NatNetSim::write_model_def(std::vector<std::byte>& out) const {
  if (capture_ && !capture_->model_def.empty()) {
    out = capture_->model_def;  // verbatim
  } else if (!sets_.empty()) {
    if (nn::encode_model_def(nn::subject_model_def(sets_, states_), server_.version(), out)) out.clear();
  } else if (nn::encode_model_def(nn::trial_model_def(trial_, set_name_), server_.version(), out)) {
    out.clear();
  }
}

std::optional<nn::Message> NatNetSim::handle_request(const std::string& command) {
  if (command == "FrameRate") {
    return nn::Response::from_float(static_cast<float>(1e9 / static_cast<double>(period_.count())));
  }
  if (command == "AnalogSamplesPerMocapFrame") return nn::Response::from_int32(0);
  if (command == "Bitstream") return nn::Response::from_string("Bitstream," + server_.version().to_string());
  if (auto v = bitstream_request(command); v && !server_.multicast()) {
    server_.set_version(*v);
    options_.version = *v;
    bitstream_changed_ = true;
    return nn::Response::from_int32(0);
  }
  if (command == "TimelinePlay" || command == "TimelineStop") {
    paused_ = command == "TimelineStop";
    return nn::Response::from_int32(0);
  }
  // Motive answers an unknown command with an sSender-shaped payload.
  nn::UnrecognizedRequest unknown;
  std::vector<std::byte> bytes;
  if (!nn::encode_message(nn::Discovery{server_.server_info().sender}, server_.version(), bytes)) {
    unknown.payload.assign(bytes.begin() + nn::kHeaderBytes, bytes.end());
  }
  return unknown;
}

std::chrono::nanoseconds NatNetSim::next_period() const {
  if (!capture_ || trial_index_ == 0) return period_;
  const double dt = capture_->times[trial_index_] - capture_->times[trial_index_ - 1];
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::max(0.0, dt) * 1e9));
}

void NatNetSim::schedule_frame() {
  next_frame_ += next_period();
  const auto now = std::chrono::steady_clock::now();
  if (next_frame_ + period_ < now) next_frame_ = now;  // fell behind: do not burst
  timer_.expires_at(next_frame_);
  timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || finished_) return;
    send_frame();
    if (!finished_) schedule_frame();
  });
}

std::uint64_t NatNetSim::stream_frame(double seconds) const {
  return static_cast<std::uint64_t>(std::llround(seconds * 1e9 / static_cast<double>(period_.count())));
}

// The state of every subject's set at the frame about to be sent (frames_sent_ into the stream);
// true when a set appeared or went, so that the frame tells clients to ask for the new models.
bool NatNetSim::script_subjects() {
  bool models_changed = false;
  for (std::size_t s = 0; s < sets_.size(); ++s) {
    nn::SetState state = frames_sent_ < appear_at_[s] ? nn::SetState::Absent : nn::SetState::Visible;
    for (const Vanish& v : vanish_) {
      if (v.set == s && state != nn::SetState::Absent && frames_sent_ >= v.from && frames_sent_ < v.to) {
        state = nn::SetState::Occluded;
      }
    }
    models_changed |= (state == nn::SetState::Absent) != (states_[s] == nn::SetState::Absent);
    states_[s] = state;
  }
  return models_changed;
}

void NatNetSim::build_frame() {
  const bool models_changed = script_subjects();
  if (sets_.empty()) {
    nn::trial_frame(trial_, trial_index_, set_name_, axes_, frame_);
  } else {
    nn::subject_frame(trial_, trial_index_, sets_, states_, axes_, frame_);
  }
  frame_.frame_number = static_cast<std::int32_t>(frame_number_);
  frame_.timestamp = static_cast<double>(period_.count()) * 1e-9 *
                     static_cast<double>(frame_number_ - first_number_);
  const std::uint64_t now = server_.ticks();
  frame_.camera_mid_exposure = now;
  frame_.camera_data_received = now;
  frame_.transmit = now;
  frame_.params = static_cast<std::int16_t>((bitstream_changed_ ? nn::kFrameBitstreamChanged : 0) |
                                            (models_changed ? nn::kFrameModelsChanged : 0));
}

void NatNetSim::send_frame() {
  if (paused_) return;
  build_frame();
  bitstream_changed_ = false;
  std::error_code ec;
  if (capture_) {
    out_ = capture_->frames[trial_index_];  // verbatim
  } else {
    ec = nn::encode_frame(frame_, options_.version, out_);
  }
  if (ec) {
    std::fprintf(stderr, "natnet-sim: frame %lld not sent: %s\n",
                 static_cast<long long>(frame_number_), ec.message().c_str());
  } else {
    server_.send_frame(out_);
  }
  ++frames_sent_;
  ++frame_number_;
  if (++trial_index_ == trial_.frame_count) {
    trial_index_ = 0;
    if (!options_.loop) stop();
  }
  if (options_.max_frames != 0 && frames_sent_ >= options_.max_frames) stop();
}

namespace {

//! The recording to serve: a C3D/TRC file, or the bundled synthetic walk for the name
//! "synthetic" (when no file of that name exists): 20 s, Plug-in Gait markers, 1 mm noise, seed 1.
Trial load_recording(const std::string& name) {
  std::error_code ec;
  if (name == "synthetic" && !std::filesystem::exists(name, ec)) {
    SynthOptions synth;
    synth.seconds = 20.0;
    synth.rate = 100.0;
    synth.noise_mm = 1.0;
    synth.seed = 1;
    Trial trial = make_synthetic_trial(synth);
    trial.source = "synthetic";  // also the marker set's name in MODELDEF
    return trial;
  }
  return load_trial(name);
}

}  // namespace

int run_natnet_sim(const NatNetSimOptions& options) {
  asio::io_context io;
  NatNetSim sim = is_capture_tsv(options.recording)
                      ? NatNetSim(io, load_capture_tsv(options.recording), options)
                      : NatNetSim(io, load_recording(options.recording), options);
  if (!options.ready_file.empty()) {
    std::ofstream ready(options.ready_file);
    ready << sim.command_port() << ' ' << sim.data_port() << '\n';
  }
  std::string sets = sim.set_name();
  if (!sim.subject_sets().empty()) {
    sets.clear();
    for (const auto& set : sim.subject_sets()) sets += set.name + ", ";
    sets += nn::kAllMarkerSet;
  }
  std::fprintf(stderr, "natnet-sim: %s on %s, command port %u, data port %u, NatNet %s, %s, marker sets %s\n",
               options.recording.c_str(), options.local_address.c_str(), sim.command_port(),
               sim.data_port(), options.version.to_string().c_str(),
               options.multicast_group.empty() ? "unicast" : options.multicast_group.c_str(), sets.c_str());
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code& ec, int) {
    if (!ec) sim.stop();
  });
  sim.start();
  while (!sim.finished() && io.run_one() > 0) {
  }
  signals.cancel();
  std::fprintf(stderr, "natnet-sim: sent %llu frames to %zu client(s), %llu bad request(s) ignored\n",
               static_cast<unsigned long long>(sim.frames_sent()), sim.client_count(),
               static_cast<unsigned long long>(sim.stats().bad_requests));
  return 0;
}

}  // namespace legik::server
