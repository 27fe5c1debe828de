// NatNetClient end to end on 127.0.0.1: against the Motive emulator (NatNetSim) and against a
// scripted fake server. Bounded in time; every port is chosen by the kernel.
#include "server/natnet_client.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "protocol/natnet_encoder.hpp"
#include "server/natnet_capture.hpp"
#include "server/natnet_sim.hpp"
#include "tests/server/natnet_loopback.hpp"
#include "tests/support/test_data.hpp"

namespace legik::server {
namespace {

namespace asio = boost::asio;
namespace nn = natnet;
using udp = asio::ip::udp;

using test::run_until;

Trial make_trial() { return test::moving_trial(/*gaps=*/true); }

NatNetClientOptions client_options(std::uint16_t port) {
  return test::loopback_client_options(port, std::chrono::milliseconds(300));
}

NatNetSimOptions sim_options(std::uint16_t command_port) {
  NatNetSimOptions o;
  o.command_port = command_port;
  o.data_port = 0;
  o.loop = true;
  return o;
}

TEST(NatNetClient, ReceivesTheSimulatorsFramesToFloatPrecision) {
  asio::io_context io;
  const Trial trial = make_trial();
  NatNetSim sim(io, trial, sim_options(0));
  sim.start();
  int checked = 0;
  NatNetClient client(io, client_options(sim.command_port()), [&](const nn::Frame& f) {
    ASSERT_EQ(f.marker_sets.size(), 1U);
    const auto k = static_cast<std::size_t>(f.frame_number - trial.first_frame) % trial.frame_count;
    const auto want = trial.frame(k);
    ASSERT_EQ(f.marker_sets[0].markers.size(), want.size());
    std::size_t valid = 0;
    for (std::size_t i = 0; i < want.size(); ++i) {
      const auto& got = f.marker_sets[0].markers[i];
      if (!want[i].valid()) {
        EXPECT_TRUE(std::isnan(got.x)) << "frame " << f.frame_number;
        continue;
      }
      ++valid;
      EXPECT_EQ(got.x, static_cast<float>(want[i].x));
      EXPECT_EQ(got.y, static_cast<float>(want[i].y));
      EXPECT_EQ(got.z, static_cast<float>(want[i].z));
    }
    EXPECT_EQ(f.labeled_markers.size(), valid);
    ++checked;
  });
  client.start();
  ASSERT_TRUE(run_until(io, [&] { return checked >= 150; }, std::chrono::seconds(5)));
  EXPECT_TRUE(client.connected());
  EXPECT_EQ(client.version(), (nn::NatNetVersion{3, 0}));
  EXPECT_EQ(client.server_info().sender.name, "Motive");
  ASSERT_TRUE(client.has_model());
  ASSERT_EQ(client.model().descriptions.size(), 1U);
  EXPECT_EQ(std::get<nn::MarkerSetDesc>(client.model().descriptions[0]).markers, trial.labels);
  EXPECT_EQ(client.stats().parse_errors, 0U);
  EXPECT_EQ(client.stats().frame_gaps, 0U);
  EXPECT_GE(sim.client_count(), 1U);
  client.stop();
  sim.stop();
}

TEST(NatNetClient, ReconnectsWhenTheServerGoesAwayAndComesBack) {
  asio::io_context io;
  const Trial trial = make_trial();
  auto sim = std::make_unique<NatNetSim>(io, trial, sim_options(0));
  const std::uint16_t port = sim->command_port();
  sim->start();
  int frames = 0;
  NatNetClient client(io, client_options(port), [&](const nn::Frame&) { ++frames; });
  client.start();
  ASSERT_TRUE(run_until(io, [&] { return frames >= 30; }, std::chrono::seconds(5)));

  sim->stop();
  sim.reset();  // the server goes away
  ASSERT_TRUE(run_until(io, [&] { return !client.connected(); }, std::chrono::seconds(3)));
  EXPECT_EQ(client.stats().server_lost, 1U);
  const int before = frames;
  run_until(io, [] { return false; }, std::chrono::milliseconds(150));  // keeps retrying
  EXPECT_EQ(frames, before);
  EXPECT_GT(client.stats().connects_sent, 1U);

  sim = std::make_unique<NatNetSim>(io, trial, sim_options(port));  // and comes back
  sim->start();
  ASSERT_TRUE(run_until(io, [&] { return frames >= before + 30; }, std::chrono::seconds(5)));
  EXPECT_TRUE(client.connected());
  EXPECT_GE(client.stats().server_infos, 2U);
  EXPECT_GE(client.stats().server_restarts, 1U);
  EXPECT_GE(client.stats().model_defs, 2U);
  client.stop();
  sim->stop();
}

TEST(NatNetClient, ReceivesACapturedMotiveSessionReplayedVerbatim) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const CapturedStream capture =
      load_capture_tsv(data / "natnet/python_natnet/raw/traffic_udp_payloads.tsv");
  ASSERT_EQ(capture.frames.size(), 518U);
  EXPECT_EQ(capture.version, (nn::NatNetVersion{3, 0}));
  asio::io_context io;
  NatNetSim sim(io, capture, sim_options(0));
  sim.start();
  int matched = 0;
  std::vector<std::byte> bytes;
  NatNetClient client(io, client_options(sim.command_port()), [&](const nn::Frame& f) {
    // Frame numbers in the capture are consecutive from 162734: find the datagram it came from.
    const auto k = static_cast<std::size_t>(f.frame_number - 162734);
    ASSERT_LT(k, capture.frames.size());
    ASSERT_FALSE(nn::encode_frame(f, {3, 0}, bytes));
    EXPECT_EQ(bytes, capture.frames[k]) << "frame " << f.frame_number;
    ++matched;
  });
  client.start();
  ASSERT_TRUE(run_until(io, [&] { return matched >= 40 && client.has_model(); },
                        std::chrono::seconds(5)));
  ASSERT_EQ(client.model().descriptions.size(), 3U);  // the capture's own MODELDEF
  EXPECT_EQ(std::get<nn::RigidBodyDesc>(client.model().descriptions[0]).name, "RaceQuad");
  EXPECT_EQ(client.stats().frame_gaps, 0U);
  client.stop();
  sim.stop();
}

//! A scripted server on a plain socket: it checks what the client sends and sends crafted frames.
class FakeServer {
 public:
  explicit FakeServer(asio::io_context& io) : io_(io), socket_(io, {asio::ip::make_address("127.0.0.1"), 0}), data_(io, {asio::ip::make_address("127.0.0.1"), 0}) {
    socket_.non_blocking(true);
  }
  std::uint16_t port() const { return socket_.local_endpoint().port(); }

  //! Runs the io_context until a message arrives from the client (or 2 s pass).
  std::optional<nn::Message> receive() {
    std::optional<nn::Message> got;
    run_until(io_, [&] {
      boost::system::error_code ec;
      const std::size_t n = socket_.receive_from(asio::buffer(buffer_), client_, 0, ec);
      if (ec) return false;
      nn::Message m;
      if (nn::parse_message(std::span(buffer_.data(), n), {3, 0}, m).ok()) got = m;
      return true;
    }, std::chrono::seconds(2));
    return got;
  }
  //! Skips keep-alives and connect retries until a message of the wanted id arrives.
  bool expect(nn::MessageId id) {
    for (int i = 0; i < 50; ++i) {
      const auto m = receive();
      if (m && nn::message_id(*m) == id) return true;
    }
    return false;
  }
  void send(const nn::Message& m, bool from_data_socket = false) {
    ASSERT_FALSE(nn::encode_message(m, {3, 0}, out_));
    send_raw(out_, from_data_socket);
  }
  void send_raw(const std::vector<std::byte>& bytes, bool from_data_socket = false) {
    (from_data_socket ? data_ : socket_).send_to(asio::buffer(bytes), client_);
  }
  //! `m` to another port of the client (e.g. its data socket), from the command or data socket.
  void send_to(const nn::Message& m, std::uint16_t client_port, bool from_data_socket) {
    ASSERT_FALSE(nn::encode_message(m, {3, 0}, out_));
    (from_data_socket ? data_ : socket_).send_to(asio::buffer(out_), udp::endpoint(client_.address(), client_port));
  }
  //! The client's CONNECT, our SERVERINFO (Motive 2.1, NatNet 3.0), its model request.
  bool handshake() {
    if (!expect(nn::MessageId::Connect)) return false;
    send(motive_info());
    return expect(nn::MessageId::RequestModelDef);
  }
  static nn::ServerInfo motive_info() {
    nn::ServerInfo info;
    info.sender = {"Motive", {2, 1, 0, 0}, {3, 0, 0, 0}};
    return info;
  }
  void send_frame(std::int32_t number, std::int16_t params = 0, bool from_data_socket = false) {
    nn::Frame f;
    f.frame_number = number;
    f.params = params;
    send(f, from_data_socket);
  }

 private:
  asio::io_context& io_;
  udp::socket socket_;
  udp::socket data_;
  udp::endpoint client_;
  std::array<std::byte, 65536> buffer_{};
  std::vector<std::byte> out_;
};

//! A client of a FakeServer that keeps the numbers of the frames it delivers.
class NatNetClientOfFakeServer : public ::testing::Test {
 protected:
  asio::io_context io;
  FakeServer server{io};
  std::vector<std::int32_t> seen;
  NatNetClient client{io, client_options(server.port()),
                      [this](const nn::Frame& f) { seen.push_back(f.frame_number); }};
};

TEST_F(NatNetClientOfFakeServer, CountsGapsDuplicatesBadPacketsAndRerequestsModelsOnFlag) {
  client.start();
  ASSERT_TRUE(server.expect(nn::MessageId::Connect));
  server.send_frame(1);  // before SERVERINFO: the version is unknown, so it is dropped
  server.send(FakeServer::motive_info());
  ASSERT_TRUE(server.expect(nn::MessageId::RequestModelDef));
  server.send(nn::ModelDef{{nn::MarkerSetDesc{"s", {"a"}}}, 0});
  server.send_frame(10);
  server.send_frame(11, 0, true);  // frames are accepted on the data socket's source too
  server.send_frame(14);           // two missing: 12, 13
  server.send_frame(14, 0, true);  // duplicate
  server.send_raw({std::byte{7}, std::byte{0}, std::byte{2}, std::byte{0}, std::byte{1},
                   std::byte{2}});  // truncated frame
  server.send_frame(15, nn::kFrameModelsChanged);
  ASSERT_TRUE(server.expect(nn::MessageId::RequestModelDef));
  EXPECT_EQ(seen, (std::vector<std::int32_t>{10, 11, 14, 15}));
  EXPECT_EQ(client.stats().frame_gaps, 2U);
  EXPECT_EQ(client.stats().frames_dropped, 3U);  // before version, duplicate, unparseable
  EXPECT_EQ(client.stats().parse_errors, 1U);
  EXPECT_EQ(client.stats().model_requests, 2U);
  EXPECT_EQ(client.stats().model_defs, 1U);
  ASSERT_TRUE(server.expect(nn::MessageId::KeepAlive));  // unicast keep-alives
  client.stop();
}

// Motive sends model definitions only when asked. A frame whose marker set the current ones do
// not describe (a new asset, its "models changed" frame lost) asks again, at most once a second.
TEST_F(NatNetClientOfFakeServer, AsksForModelsAgainWhenAFrameCarriesAnUndescribedMarkerSet) {
  client.start();
  ASSERT_TRUE(server.handshake());
  server.send(nn::ModelDef{{nn::MarkerSetDesc{"A", {"a"}}, nn::MarkerSetDesc{"all", {"A_a"}}}, 0});
  const auto frame = [&](std::int32_t number, std::vector<std::string> sets) {
    nn::Frame f;
    f.frame_number = number;
    for (auto& name : sets) f.marker_sets.push_back({std::move(name), {nn::Vec3f{1, 2, 3}}});
    server.send(f);
  };
  frame(10, {"A", "all"});
  ASSERT_TRUE(run_until(io, [&] { return seen.size() == 1; }, std::chrono::seconds(2)));
  EXPECT_EQ(client.stats().model_requests, 1U) << "every set described: no request";
  const auto asked_at = std::chrono::steady_clock::now();
  frame(11, {"A", "B", "all"});  // B's asset is new
  ASSERT_TRUE(server.expect(nn::MessageId::RequestModelDef));
  EXPECT_EQ(client.stats().undescribed_sets, 1U);
  frame(12, {"A", "B", "all"});  // the reply is not there yet: no second request
  ASSERT_TRUE(run_until(io, [&] { return seen.size() == 3; }, std::chrono::seconds(2)));
  EXPECT_EQ(client.stats().model_requests, 2U);
  server.send(nn::ModelDef{{nn::MarkerSetDesc{"A", {"a"}}, nn::MarkerSetDesc{"B", {"a"}},
                            nn::MarkerSetDesc{"all", {"A_a", "B_a"}}}, 0});
  ASSERT_TRUE(run_until(io, [&] { return client.stats().model_defs == 2; }, std::chrono::seconds(2)));
  frame(13, {"A", "B", "all"});
  ASSERT_TRUE(run_until(io, [&] { return seen.size() == 4; }, std::chrono::seconds(2)));
  EXPECT_EQ(client.stats().model_requests, 2U) << "B described now";
  EXPECT_EQ(client.stats().undescribed_sets, 1U);
  frame(14, {"A", "C", "all"});  // within a second of the last such request: not asked yet
  ASSERT_TRUE(run_until(io, [&] { return seen.size() == 5; }, std::chrono::seconds(2)));
  if (std::chrono::steady_clock::now() - asked_at < std::chrono::milliseconds(900)) {
    EXPECT_EQ(client.stats().undescribed_sets, 1U);  // (a stalled machine may have passed the second)
  }
  client.stop();
}

// A forged SERVERINFO (another NatNet version) or MODELDEF from another port of the server's host,
// or sent to the client's data socket, is no reply to the client's requests: it changes neither
// the stream's version nor its model, and is counted as a bad packet.
TEST_F(NatNetClientOfFakeServer, IgnoresServerInfoAndModelsThatAreNotRepliesFromTheServersCommandPort) {
  client.start();
  ASSERT_TRUE(server.handshake());
  server.send(nn::ModelDef{{nn::MarkerSetDesc{"s", {"a"}}}, 0});
  server.send_frame(10);
  ASSERT_TRUE(run_until(io, [&] { return !seen.empty(); }, std::chrono::seconds(2)));
  nn::ServerInfo forged = FakeServer::motive_info();
  forged.sender.natnet_version = {2, 5, 0, 0};
  const nn::ModelDef forged_model{{nn::MarkerSetDesc{"forged", {"x", "y"}}}, 0};
  server.send(forged, /*from_data_socket=*/true);                          // another port
  server.send(forged_model, /*from_data_socket=*/true);
  server.send_to(forged, client.data_local_port(), /*from_data_socket=*/false);  // to the data socket
  server.send_to(forged_model, client.data_local_port(), /*from_data_socket=*/false);
  server.send_frame(11);
  ASSERT_TRUE(run_until(io, [&] { return seen.size() >= 2; }, std::chrono::seconds(2)));
  EXPECT_EQ(seen, (std::vector<std::int32_t>{10, 11}));
  EXPECT_EQ(client.version(), (nn::NatNetVersion{3, 0}));
  EXPECT_EQ(client.stats().server_infos, 1U);
  EXPECT_EQ(client.stats().model_defs, 1U);
  EXPECT_EQ(std::get<nn::MarkerSetDesc>(client.model().descriptions.at(0)).name, "s");
  EXPECT_EQ(client.stats().spoofed_packets, 4U);
  EXPECT_GE(client.bad_packets(), 4U);
  client.stop();
}

// A client that is not read from (its io_context never runs) fills its socket buffer; what the
// kernel drops beyond it is reported by kernel_drops(), so a flood's losses are visible in /metrics.
TEST(NatNetClient, ReportsDatagramsTheKernelDroppedWhenItsBufferIsFull) {
  asio::io_context io;
  NatNetClientOptions o = client_options(9);  // never contacted: the client is not started
  NatNetClient client(io, o, {});
  EXPECT_EQ(client.kernel_drops(), 0u);
  asio::io_context send_io;
  udp::socket out(send_io, udp::endpoint(udp::v4(), 0));
  const udp::endpoint to(asio::ip::make_address("127.0.0.1"), client.data_local_port());
  const std::vector<std::byte> datagram(1400, std::byte{0x5A});
  // The buffer is at most a few MiB (rmem_max): 20,000 datagrams of 1.4 kB overflow it.
  for (int i = 0; i < 20000 && client.kernel_drops() == 0; ++i) {
    boost::system::error_code ec;
    out.send_to(asio::buffer(datagram), to, 0, ec);
  }
  EXPECT_GT(client.kernel_drops(), 0u);
  EXPECT_EQ(client.bad_packets(), 0u) << "nothing was read, so nothing was parsed";
}

TEST(NatNetClient, RejectsBadAddresses) {
  asio::io_context io;
  NatNetClientOptions o;
  o.server_address = "not-an-ip";
  EXPECT_THROW(NatNetClient(io, o, {}), std::runtime_error);
  o = NatNetClientOptions{};
  o.multicast = true;
  o.multicast_group = "10.1.2.3";
  EXPECT_THROW(NatNetClient(io, o, {}), std::runtime_error);
}

}  // namespace
}  // namespace legik::server
