#include "protocol/natnet_parser.hpp"

#include <gtest/gtest.h>

#include <variant>

#include "tests/support/byte_files.hpp"
#include "tests/support/test_data.hpp"

namespace legik::natnet {
namespace {

using test::read_bytes;

constexpr NatNetVersion k25{2, 5};
constexpr NatNetVersion k27{2, 7};
constexpr NatNetVersion k29{2, 9};
constexpr NatNetVersion k30{3, 0};

void expect_vec(const Vec3f& p, double x, double y, double z, double tol) {
  EXPECT_NEAR(p.x, x, tol);
  EXPECT_NEAR(p.y, y, tol);
  EXPECT_NEAR(p.z, z, tol);
}

Frame strict_frame(const std::filesystem::path& file, NatNetVersion v) {
  const auto bytes = read_bytes(file);
  Frame frame;
  const ParseResult r = parse_frame(bytes, v, frame, ParseMode::Strict);
  EXPECT_TRUE(r.ok()) << file << ": " << r.error.message();
  EXPECT_EQ(r.consumed + 4, bytes.size()) << file;
  return frame;
}

Sender strict_sender(const std::filesystem::path& file, NatNetVersion v) {
  const auto bytes = read_bytes(file);
  Message m;
  const ParseResult r = parse_message(bytes, v, m, ParseMode::Strict);
  EXPECT_TRUE(r.ok()) << file << ": " << r.error.message();
  if (const auto* info = std::get_if<ServerInfo>(&m)) return info->sender;
  if (const auto* c = std::get_if<Connect>(&m)) return c->sender.value_or(Sender{});
  if (const auto* d = std::get_if<Discovery>(&m)) return d->sender;
  ADD_FAILURE() << file << " is not a sender-shaped message";
  return {};
}

TEST(NatNetParser, OptirxSenderPacketsGiveTheirVersion) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = data / "natnet" / "optirx";
  for (auto [file, minor] : {std::pair{"frame-motive-1.5.0-000.bin", 5},
                             std::pair{"frame-motive-1.7.2-000.bin", 7},
                             std::pair{"frame-motive-1.9.0-000.bin", 9}}) {
    const Sender s = strict_sender(dir / file, k30);
    EXPECT_EQ(s.name, "NatNetLib") << file;
    const std::array<std::uint8_t, 4> expected{2, static_cast<std::uint8_t>(minor), 0, 0};
    EXPECT_EQ(s.app_version, expected) << file;
    EXPECT_EQ(s.natnet_version, expected) << file;
  }
}

TEST(NatNetParser, Motive150FrameIsNatNet25) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Frame f = strict_frame(data / "natnet/optirx/frame-motive-1.5.0-001.bin", k25);
  EXPECT_EQ(f.frame_number, 92881);
  ASSERT_EQ(f.marker_sets.size(), 2U);
  EXPECT_EQ(f.marker_sets[0].name, "Rigid Body 1");
  EXPECT_EQ(f.marker_sets[1].name, "all");
  ASSERT_EQ(f.marker_sets[0].markers.size(), 3U);
  expect_vec(f.marker_sets[0].markers[0], -0.30157, 0.08478, 1.11433, 1e-4);
  expect_vec(f.marker_sets[0].markers[1], -0.23079, 0.04755, 1.13532, 1e-4);
  expect_vec(f.marker_sets[0].markers[2], -0.25712, -0.01496, 1.12091, 1e-4);
  ASSERT_EQ(f.other_markers.size(), 2U);
  expect_vec(f.other_markers[0], -0.24561, 0.16878, 1.27533, 1e-3);
  expect_vec(f.other_markers[1], -0.11109, 0.12732, 1.24005, 1e-3);
  ASSERT_EQ(f.rigid_bodies.size(), 1U);
  const auto& rb = f.rigid_bodies[0];
  EXPECT_EQ(rb.id, 1);
  expect_vec(rb.pos, -0.263158, 0.039127, 1.123518, 1e-6);
  EXPECT_EQ(rb.marker_ids, (std::vector<std::int32_t>{1, 2, 3}));
  ASSERT_EQ(rb.marker_sizes.size(), 3U);
  EXPECT_NEAR(rb.marker_sizes[0], 0.024, 1e-6);
  EXPECT_NEAR(rb.mean_error, 6.56e-6, 1e-8);
  EXPECT_TRUE(f.skeletons.empty());
  ASSERT_EQ(f.labeled_markers.size(), 3U);
  for (std::uint32_t i = 0; i < 3; ++i) {
    EXPECT_EQ(f.labeled_markers[i].id, i + 1);
    EXPECT_EQ(f.labeled_markers[i].model_id(), 0U);
    EXPECT_NEAR(f.labeled_markers[i].size, 0.024, 1e-6);
    EXPECT_EQ(f.labeled_markers[i].params, 0);  // 2.5: no params on the wire
  }
  EXPECT_NEAR(f.latency, 775.3009, 1e-3);
  EXPECT_EQ(f.timecode, 0U);
  EXPECT_EQ(f.timestamp, 0.0);  // 2.5: no timestamp
  EXPECT_EQ(strict_frame(data / "natnet/optirx/frame-motive-1.5.0-002.bin", k25).frame_number,
            92882);
}

TEST(NatNetParser, Motive172FrameIsNatNet27) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Frame f = strict_frame(data / "natnet/optirx/frame-motive-1.7.2-001.bin", k27);
  EXPECT_EQ(f.frame_number, 411213);
  ASSERT_GE(f.marker_sets.size(), 1U);
  EXPECT_EQ(f.marker_sets[0].name, "Rigid Body 1");
  ASSERT_EQ(f.marker_sets[0].markers.size(), 3U);
  expect_vec(f.marker_sets[0].markers[0], -0.053690, 0.099419, -1.398518, 1e-4);
  expect_vec(f.marker_sets[0].markers[2], 0.023839, 0.072290, -1.388070, 1e-4);
  ASSERT_EQ(f.other_markers.size(), 2U);
  expect_vec(f.other_markers[0], -0.254053, 0.055445, -1.432309, 1e-3);
  ASSERT_EQ(f.rigid_bodies.size(), 1U);
  EXPECT_EQ(f.rigid_bodies[0].marker_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(f.rigid_bodies[0].params, 1);
  EXPECT_TRUE(f.rigid_bodies[0].tracking_valid());
  ASSERT_EQ(f.labeled_markers.size(), 3U);
  EXPECT_EQ(f.labeled_markers[0].params, 2);
  EXPECT_NEAR(f.latency, 3426.7749, 1e-3);
  EXPECT_NEAR(f.timestamp, 3426.775, 1e-3);
  EXPECT_EQ(f.params, 0);
  const Frame g = strict_frame(data / "natnet/optirx/frame-motive-1.7.2-002.bin", k27);
  EXPECT_EQ(g.frame_number, 411214);
  EXPECT_NEAR(g.timestamp, 3426.78333, 1e-4);
}

TEST(NatNetParser, Motive190FrameIsNatNet29) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Frame f = strict_frame(data / "natnet/optirx/frame-motive-1.9.0-001.bin", k29);
  EXPECT_EQ(f.frame_number, 11823217);
  ASSERT_EQ(f.marker_sets.size(), 2U);
  EXPECT_EQ(f.marker_sets[0].name, "Triangle");
  EXPECT_EQ(f.marker_sets[1].name, "all");
  expect_vec(f.marker_sets[0].markers[0], 0.344206, 0.015133, 0.150544, 1e-4);
  expect_vec(f.marker_sets[0].markers[2], 0.200077, 0.016285, 0.355402, 1e-4);
  EXPECT_TRUE(f.other_markers.empty());
  ASSERT_EQ(f.rigid_bodies.size(), 1U);
  const auto& rb = f.rigid_bodies[0];
  EXPECT_EQ(rb.id, 2);
  expect_vec(rb.pos, 0.245339, 0.016960, 0.220160, 1e-6);
  EXPECT_NEAR(rb.quat.x, 0.001915, 1e-6);
  EXPECT_NEAR(rb.quat.w, -0.999869, 1e-6);
  EXPECT_NEAR(rb.marker_sizes[1], 0.0209, 1e-4);
  EXPECT_NEAR(rb.mean_error, 1.156e-4, 1e-7);
  EXPECT_EQ(rb.params, 1);
  ASSERT_EQ(f.labeled_markers.size(), 3U);
  for (std::uint32_t i = 0; i < 3; ++i) {
    EXPECT_EQ(f.labeled_markers[i].id, 0x20001U + i);
    EXPECT_EQ(f.labeled_markers[i].model_id(), 2U);
    EXPECT_EQ(f.labeled_markers[i].marker_id(), i + 1);
    EXPECT_EQ(f.labeled_markers[i].params, 10);
  }
  EXPECT_TRUE(f.force_plates.empty());
  EXPECT_NEAR(f.latency, 98526.805, 1e-2);
  EXPECT_NEAR(f.timestamp, 98526.80833, 1e-4);
  EXPECT_NEAR(strict_frame(data / "natnet/optirx/frame-motive-1.9.0-002.bin", k29).timestamp,
              98526.81667, 1e-4);
}

TEST(NatNetParser, Motive21FrameIsNatNet30) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Frame f = strict_frame(data / "natnet/python_natnet/mocapframe_packet_v3.bin", k30);
  EXPECT_EQ(f.frame_number, 162734);
  EXPECT_TRUE(f.marker_sets.empty());
  ASSERT_EQ(f.other_markers.size(), 5U);
  expect_vec(f.other_markers[0], 0.127216, 1.505028, -0.885828, 1e-6);
  ASSERT_EQ(f.rigid_bodies.size(), 1U);
  const auto& rb = f.rigid_bodies[0];
  EXPECT_EQ(rb.id, 2);
  expect_vec(rb.pos, 0.1744466, 1.4471314, -0.7343040, 1e-7);
  EXPECT_NEAR(rb.quat.x, -0.05459423, 1e-8);
  EXPECT_NEAR(rb.quat.y, 0.5099482, 1e-7);
  EXPECT_NEAR(rb.quat.z, 0.04370357, 1e-8);
  EXPECT_NEAR(rb.quat.w, -0.8573577, 1e-7);
  EXPECT_NEAR(rb.mean_error, 0.0005152203, 1e-10);
  EXPECT_TRUE(rb.tracking_valid());
  EXPECT_TRUE(rb.markers.empty());
  EXPECT_TRUE(f.skeletons.empty());
  ASSERT_EQ(f.labeled_markers.size(), 6U);
  const auto& m0 = f.labeled_markers[0];
  EXPECT_EQ(m0.model_id(), 2U);
  EXPECT_EQ(m0.marker_id(), 1U);
  expect_vec(m0.pos, 0.1272162, 1.5050275, -0.8858284, 1e-7);
  EXPECT_NEAR(m0.size, 0.02143982, 1e-8);
  EXPECT_EQ(m0.params, 10);
  EXPECT_NEAR(m0.residual, 0.0002074828, 1e-10);
  const auto& m5 = f.labeled_markers[5];
  EXPECT_EQ(m5.model_id(), 0U);
  EXPECT_EQ(m5.marker_id(), 50007U);
  expect_vec(m5.pos, 0.1708117, 1.5076591, -0.8402346, 1e-7);
  EXPECT_NEAR(m5.size, 0.02015734, 1e-8);
  EXPECT_EQ(m5.params, 18);
  EXPECT_NEAR(m5.residual, 0.0005593782, 1e-10);
  EXPECT_TRUE(f.force_plates.empty());
  EXPECT_TRUE(f.devices.empty());
  EXPECT_EQ(f.timecode, 0U);
  EXPECT_NEAR(f.timestamp, 1356.1166666666666, 1e-9);
  EXPECT_EQ(f.camera_mid_exposure, 1416497730518U);
  EXPECT_EQ(f.camera_data_received, 1416497745808U);
  EXPECT_EQ(f.transmit, 1416497748722U);
  EXPECT_EQ(f.params, 0);
  // SampleClient's latencies for this frame, from the hi-res stamps and the server clock.
  EXPECT_NEAR((f.transmit - f.camera_data_received) / 3312787.0 * 1e3, 0.88, 0.005);
  EXPECT_NEAR((f.transmit - f.camera_mid_exposure) / 3312787.0 * 1e3, 5.50, 0.005);
}

TEST(NatNetParser, ServerInfoV3) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto bytes = read_bytes(data / "natnet/python_natnet/serverinfo_packet_v3.bin");
  ServerInfo info;
  const ParseResult r = parse_server_info(bytes, info);
  ASSERT_TRUE(r.ok()) << r.error.message();
  EXPECT_EQ(info.sender.name, "Motive");  // the garbage after the NUL is ignored
  EXPECT_EQ(info.sender.app_version, (std::array<std::uint8_t, 4>{2, 1, 0, 0}));
  EXPECT_EQ(info.sender.natnet_version, (std::array<std::uint8_t, 4>{3, 0, 0, 0}));
  EXPECT_TRUE(info.has_connection_info);
  EXPECT_EQ(info.high_res_clock_frequency, 3312787U);
  EXPECT_EQ(info.data_port, 1511);
  EXPECT_TRUE(info.is_multicast);
  EXPECT_EQ(info.multicast_address, (std::array<std::uint8_t, 4>{239, 255, 42, 99}));
}

TEST(NatNetParser, ModelDefV3) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto bytes = read_bytes(data / "natnet/python_natnet/modeldef_packet_v3.bin");
  ModelDef model;
  const ParseResult r = parse_model_def(bytes, k30, model);
  ASSERT_TRUE(r.ok()) << r.error.message();
  ASSERT_EQ(model.descriptions.size(), 3U);
  const auto& rb = std::get<RigidBodyDesc>(model.descriptions[0]);
  EXPECT_EQ(rb.name, "RaceQuad");
  EXPECT_EQ(rb.id, 2);
  EXPECT_EQ(rb.parent_id, -1);
  EXPECT_EQ(rb.offset, (Vec3f{0, 0, 0}));
  ASSERT_EQ(rb.marker_offsets.size(), 5U);
  expect_vec(rb.marker_offsets[0], 0.16115899, 0.0350516, -0.0321813, 1e-8);
  expect_vec(rb.marker_offsets[1], -0.030819, 0.0397819, -0.0219901, 1e-8);
  expect_vec(rb.marker_offsets[2], 0.18753099, -0.0333833, 0.148081, 1e-8);
  expect_vec(rb.marker_offsets[3], -0.0748715, 6.68607e-05, 0.0329233, 1e-8);
  expect_vec(rb.marker_offsets[4], -0.0580382, -0.0319419, -0.136807, 1e-8);
  EXPECT_EQ(rb.active_labels, (std::vector<std::int32_t>(5, 0)));
  EXPECT_TRUE(rb.marker_names.empty());  // 4.0+ only
  const auto& set = std::get<MarkerSetDesc>(model.descriptions[1]);
  EXPECT_EQ(set.name, "RaceQuad");
  EXPECT_EQ(set.markers, (std::vector<std::string>{"Marker1", "Marker2", "Marker3", "Marker4",
                                                   "Marker5"}));
  const auto& all = std::get<MarkerSetDesc>(model.descriptions[2]);
  EXPECT_EQ(all.name, "all");
  EXPECT_EQ(all.markers.size(), 5U);
  EXPECT_EQ(all.markers[0], "RaceQuad_1");
  EXPECT_EQ(all.markers[4], "RaceQuad_5");
}

TEST(NatNetParser, CommandChannelPacketsV3) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = data / "natnet/python_natnet";
  for (const char* file : {"connect_packet_v3.bin", "discovery_packet_v3.bin"}) {
    const Sender s = strict_sender(dir / file, k30);
    EXPECT_EQ(s.name, "NatNetLib");
    EXPECT_EQ(s.app_version, (std::array<std::uint8_t, 4>{3, 0, 0, 0}));
    EXPECT_EQ(s.natnet_version, (std::array<std::uint8_t, 4>{3, 0, 0, 0}));
  }
  Message m;
  ASSERT_TRUE(parse_message(read_bytes(dir / "echorequest_packet_v3.bin"), k30, m).ok());
  EXPECT_EQ(std::get<EchoRequest>(m).client_timestamp, 278554190U);
  ASSERT_TRUE(parse_message(read_bytes(dir / "echoresponse_packet_v3.bin"), k30, m).ok());
  EXPECT_EQ(std::get<EchoResponse>(m).request_timestamp, 278554190U);
  EXPECT_EQ(std::get<EchoResponse>(m).server_receive_ticks, 1416498545924U);
  ASSERT_TRUE(parse_message(read_bytes(dir / "requestmodeldef_packet_v3.bin"), k30, m).ok());
  EXPECT_TRUE(std::holds_alternative<RequestModelDef>(m));
}

TEST(NatNetParser, ExtractedRequestsAndResponses) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = data / "natnet/python_natnet/extracted_from_pcap";
  Message m;
  auto parse = [&](const char* file) {
    const ParseResult r = parse_message(read_bytes(dir / file), k30, m);
    EXPECT_TRUE(r.ok()) << file << ": " << r.error.message();
  };
  parse("pcap007-msg2-request-FrameRate.bin");
  EXPECT_EQ(std::get<Request>(m).command, "FrameRate");
  parse("pcap015-msg2-request-AnalogSamplesPerMocapFrame.bin");
  EXPECT_EQ(std::get<Request>(m).command, "AnalogSamplesPerMocapFrame");
  parse("pcap018-msg2-request-TestRequest.bin");
  EXPECT_EQ(std::get<Request>(m).command, "TestRequest");
  parse("pcap005-msg2-request-service20.bin");
  EXPECT_EQ(std::get<Request>(m).command.rfind("service20,-1,", 0), 0U);
  parse("pcap009-msg3-response-FrameRate-float120.bin");
  EXPECT_EQ(std::get<Response>(m).as_float(), 120.0F);
  parse("pcap016-msg3-response-AnalogSamples-int0.bin");
  EXPECT_EQ(std::get<Response>(m).as_int32(), 0);
  parse("pcap006-msg3-response-service20-9bytes.bin");
  EXPECT_EQ(std::get<Response>(m).payload.size(), 9U);
  parse("pcap019-msg100-unrecognized-request-reply.bin");
  EXPECT_EQ(std::get<UnrecognizedRequest>(m).payload.size(), 264U);
}

}  // namespace
}  // namespace legik::natnet
