#include "server/natnet_sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <boost/asio/ip/multicast.hpp>
#include <boost/asio/signal_set.hpp>

#include "protocol/natnet_encoder.hpp"
#include "protocol/natnet_parser.hpp"
#include "solver/synthetic_trial.hpp"

namespace legik::server {
namespace {

namespace asio = boost::asio;
namespace nn = natnet;
using udp = asio::ip::udp;

constexpr std::size_t kMaxClients = 64;  // oldest client dropped beyond this
constexpr std::uint64_t kTicksPerSecond = 1'000'000'000;

asio::ip::address loopback_address(const std::string& text) {
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(text, ec);
  if (ec || !address.is_v4() || !address.is_loopback()) {
    throw std::runtime_error("--local " + text + ": the emulator serves loopback only (127.x.x.x)");
  }
  return address;
}

udp::socket bind_socket(asio::io_context& io, const asio::ip::address& address,
                        std::uint16_t port, const char* what) {
  udp::socket socket(io);
  boost::system::error_code ec;
  socket.open(udp::v4(), ec);
  if (!ec) socket.bind({address, port}, ec);
  if (ec) {
    throw std::runtime_error(std::string("cannot bind the ") + what + " socket to " +
                             address.to_string() + ":" + std::to_string(port) + ": " +
                             ec.message());
  }
  return socket;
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

}  // namespace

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
      command_socket_(bind_socket(io, loopback_address(options.local_address),
                                  options.command_port, "command")),
      data_socket_(bind_socket(io, loopback_address(options.local_address), options.data_port,
                               "data")),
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
  if (!options_.multicast_group.empty()) {
    boost::system::error_code ec;
    const auto group = asio::ip::make_address(options_.multicast_group, ec);
    if (ec || !group.is_multicast() || !group.is_v4()) {
      throw std::runtime_error("--multicast " + options_.multicast_group +
                               ": not an IPv4 multicast group");
    }
    multicast_ = true;
    multicast_target_ = {group, options_.data_port == 0 ? nn::kDefaultDataPort
                                                        : options_.data_port};
    // Keep group traffic on the loopback interface.
    data_socket_.set_option(asio::ip::multicast::outbound_interface(
        loopback_address(options_.local_address).to_v4()));
    data_socket_.set_option(asio::ip::multicast::enable_loopback(true));
    data_socket_.set_option(asio::ip::multicast::hops(1));
  }
  first_number_ = options_.first_frame >= 0 ? options_.first_frame : trial_.first_frame;
  frame_number_ = first_number_;
  build_frame();
  if (auto ec = nn::encode_frame(frame_, options_.version, out_)) {
    throw std::runtime_error(trial_.source + ": cannot stream as NatNet: " + ec.message());
  }
}

std::uint16_t NatNetSim::command_port() const { return command_socket_.local_endpoint().port(); }
std::uint16_t NatNetSim::data_port() const {
  return multicast_ ? multicast_target_.port() : data_socket_.local_endpoint().port();
}

std::uint64_t NatNetSim::ticks() const {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() -
                                                           start_time_)
          .count());
}

void NatNetSim::start() {
  start_time_ = std::chrono::steady_clock::now();
  next_frame_ = start_time_;
  receive_command();
  schedule_frame();
}

void NatNetSim::stop() {
  finished_ = true;
  timer_.cancel();
  boost::system::error_code ignored;
  command_socket_.close(ignored);
  data_socket_.close(ignored);
}

nn::ServerInfo NatNetSim::server_info() const {
  nn::ServerInfo info;
  info.sender.name = "Motive";
  info.sender.app_version = {3, 1, 0, 0};
  info.sender.natnet_version = {options_.version.major, options_.version.minor, 0, 0};
  info.has_connection_info = nn::has(options_.version, nn::Feature::ServerInfoConnection);
  info.high_res_clock_frequency = kTicksPerSecond;
  info.data_port = data_port();
  info.is_multicast = multicast_;
  if (multicast_) info.multicast_address = multicast_target_.address().to_v4().to_bytes();
  return info;
}

void NatNetSim::receive_command() {
  command_socket_.async_receive_from(
      asio::buffer(receive_buffer_), sender_,
      [this](const boost::system::error_code& ec, std::size_t bytes) {
        if (ec == asio::error::operation_aborted || finished_) return;
        if (!ec) on_command(bytes);
        receive_command();
      });
}

void NatNetSim::on_command(std::size_t bytes) {
  nn::Message message;
  const auto packet = std::span<const std::byte>(receive_buffer_.data(), bytes);
  const nn::ParseResult r = nn::parse_message(packet, options_.version, message,
                                              nn::ParseMode::Lenient);
  if (r.error) {
    std::fprintf(stderr, "natnet-sim: ignored a bad packet from %s: %s\n",
                 sender_.address().to_string().c_str(), r.error.message().c_str());
    return;
  }
  handle(message, sender_);
}

void NatNetSim::handle(const nn::Message& message, const udp::endpoint& from) {
  switch (nn::message_id(message)) {
    case nn::MessageId::Connect:
      add_client(from);
      reply(server_info(), from);
      break;
    case nn::MessageId::Discovery: reply(server_info(), from); break;
    case nn::MessageId::KeepAlive: add_client(from); break;
    case nn::MessageId::Disconnect:
      clients_.erase(std::remove(clients_.begin(), clients_.end(), from), clients_.end());
      break;
    case nn::MessageId::RequestModelDef:
      if (capture_ && !capture_->model_def.empty()) {
        boost::system::error_code ignored;
        command_socket_.send_to(asio::buffer(capture_->model_def), from, 0, ignored);
      } else {
        reply(nn::trial_model_def(trial_, set_name_), from);
      }
      break;
    case nn::MessageId::RequestFrameOfData: reply(frame_, from); break;
    case nn::MessageId::EchoRequest:
      reply(nn::EchoResponse{std::get<nn::EchoRequest>(message).client_timestamp, ticks()}, from);
      break;
    case nn::MessageId::Request:
      handle_request(std::get<nn::Request>(message).command, from);
      break;
    default: break;  // server-to-client messages: nothing to answer
  }
}

void NatNetSim::handle_request(const std::string& command, const udp::endpoint& from) {
  if (command == "FrameRate") {
    reply(nn::Response::from_float(static_cast<float>(1e9 / static_cast<double>(period_.count()))),
          from);
  } else if (command == "AnalogSamplesPerMocapFrame") {
    reply(nn::Response::from_int32(0), from);
  } else if (command == "Bitstream") {
    reply(nn::Response::from_string("Bitstream," + options_.version.to_string()), from);
  } else if (auto v = bitstream_request(command); v && !multicast_) {
    options_.version = *v;
    bitstream_changed_ = true;
    reply(nn::Response::from_int32(0), from);
  } else if (command == "TimelinePlay" || command == "TimelineStop") {
    paused_ = command == "TimelineStop";
    reply(nn::Response::from_int32(0), from);
  } else {
    // Motive answers an unknown command with an sSender-shaped payload.
    nn::UnrecognizedRequest unknown;
    std::vector<std::byte> bytes;
    if (!nn::encode_message(nn::Discovery{server_info().sender}, options_.version, bytes)) {
      unknown.payload.assign(bytes.begin() + nn::kHeaderBytes, bytes.end());
    }
    reply(unknown, from);
  }
}

void NatNetSim::reply(const nn::Message& message, const udp::endpoint& to) {
  std::vector<std::byte> bytes;
  if (auto ec = nn::encode_message(message, options_.version, bytes)) {
    std::fprintf(stderr, "natnet-sim: cannot encode a reply: %s\n", ec.message().c_str());
    return;
  }
  boost::system::error_code ec;
  command_socket_.send_to(asio::buffer(bytes), to, 0, ec);
}

void NatNetSim::add_client(const udp::endpoint& client) {
  if (std::find(clients_.begin(), clients_.end(), client) != clients_.end()) return;
  if (clients_.size() == kMaxClients) clients_.erase(clients_.begin());
  clients_.push_back(client);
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

void NatNetSim::build_frame() {
  nn::trial_frame(trial_, trial_index_, set_name_, axes_, frame_);
  frame_.frame_number = static_cast<std::int32_t>(frame_number_);
  frame_.timestamp = static_cast<double>(period_.count()) * 1e-9 *
                     static_cast<double>(frame_number_ - first_number_);
  const std::uint64_t now = ticks();
  frame_.camera_mid_exposure = now;
  frame_.camera_data_received = now;
  frame_.transmit = now;
  frame_.params = bitstream_changed_ ? nn::kFrameBitstreamChanged : std::int16_t{0};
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
    boost::system::error_code ignored;
    if (multicast_) {
      data_socket_.send_to(asio::buffer(out_), multicast_target_, 0, ignored);
    } else {
      for (const auto& client : clients_) data_socket_.send_to(asio::buffer(out_), client, 0, ignored);
    }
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
  std::fprintf(stderr, "natnet-sim: %s on %s, command port %u, data port %u, NatNet %s, %s\n",
               options.recording.c_str(), options.local_address.c_str(), sim.command_port(),
               sim.data_port(), options.version.to_string().c_str(),
               options.multicast_group.empty() ? "unicast" : options.multicast_group.c_str());
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code& ec, int) {
    if (!ec) sim.stop();
  });
  sim.start();
  while (!sim.finished() && io.run_one() > 0) {
  }
  signals.cancel();
  std::fprintf(stderr, "natnet-sim: sent %llu frames to %zu client(s)\n",
               static_cast<unsigned long long>(sim.frames_sent()), sim.client_count());
  return 0;
}

}  // namespace legik::server
