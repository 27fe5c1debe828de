// legikd's NatNet server output in process, over loopback sockets: CONNECT -> SERVERINFO, frames
// with the skeleton to the connected client (parsed with our parser), the "models changed" bit
// once the rest pose is learnt, SetProperty naming before the next MODELDEF, no allocation per
// frame, and the cost of one publish; one skeleton per subject, a subject added live joining the
// MODELDEF.

#include "server/natnet_publisher.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "protocol/natnet_encoder.hpp"
#include "protocol/natnet_parser.hpp"
#include "server/output_axes.hpp"
#include "tests/server/udp_receive.hpp"
#include "tests/server/walk_frames.hpp"
#include "tests/support/alloc_guard.hpp"

namespace legik::server {
namespace {

namespace nn = natnet;

struct NatNetPublisherTest : ::testing::Test {
  asio::io_context io;
  Metrics metrics;
  udp::socket client{io, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0)};

  static NatNetOutputConfig config(const std::string& version = "3.1") {
    NatNetOutputConfig c;
    c.enabled = true;
    c.command_port = 0;
    c.data_port = 0;
    c.natnet_version = version;
    return c;
  }

  static NatNetOutputStream stream() {
    NatNetOutputStream s;
    s.chains = test::leg_chains();
    s.labels = test::walk_trial().labels;
    s.rate_hz = 120.0;
    s.to_bone_frame = up_rotation(UpAxis::Z, UpAxis::Y);
    s.marker_axes = nn::AxisConversion::ZUpToYUp;
    return s;
  }

  void send(const NatNetPublisher& pub, const nn::Message& m) {
    std::vector<std::byte> bytes;
    ASSERT_FALSE(nn::encode_message(m, nn::NatNetVersion{3, 1}, bytes));
    client.send_to(asio::buffer(bytes), udp::endpoint(asio::ip::make_address_v4("127.0.0.1"),
                                                     pub.server().command_port()));
    // Let the server's receive handler run (loopback delivers at once; bounded anyway).
    for (int i = 0; i < 100 && io.poll() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    io.restart();
  }

  std::vector<std::vector<std::byte>> received() {
    std::vector<std::vector<std::byte>> out;
    for (const std::string& s : test::receive_all(client)) {
      const auto* p = reinterpret_cast<const std::byte*>(s.data());
      out.emplace_back(p, p + s.size());
    }
    return out;
  }

  static std::uint16_t id_of(const std::vector<std::byte>& d) {
    return static_cast<std::uint16_t>(std::to_integer<unsigned>(d[0]) | (std::to_integer<unsigned>(d[1]) << 8));
  }
};

TEST_F(NatNetPublisherTest, ConnectedClientGetsFramesWithTheSkeleton) {
  NatNetPublisher pub(io, metrics, config(), stream());
  pub.publish(test::walk_frame(0));  // no client yet: nothing sent
  EXPECT_EQ(metrics.counters.natnet_server.frames, 0U);
  send(pub, nn::Connect{});
  auto got = received();
  ASSERT_EQ(got.size(), 1U);
  nn::ServerInfo info;
  ASSERT_TRUE(nn::parse_server_info(got[0], info).ok());
  EXPECT_EQ(info.sender.name, "legikd");
  EXPECT_EQ(info.data_port, pub.server().data_port());
  EXPECT_EQ(metrics.counters.natnet_server.clients, 1U);

  pub.publish(test::walk_frame(1));
  got = received();
  ASSERT_EQ(got.size(), 1U);
  nn::Frame f;
  ASSERT_TRUE(nn::parse_frame(got[0], nn::NatNetVersion{3, 1}, f).ok());
  EXPECT_EQ(f.frame_number, 1);
  ASSERT_EQ(f.skeletons.size(), 1U);
  ASSERT_EQ(f.skeletons[0].bones.size(), 21U);
  EXPECT_TRUE(f.skeletons[0].bones[0].tracking_valid());
  EXPECT_EQ(f.labeled_markers.size(), test::walk_trial().labels.size());
  // The rest pose was learnt from frame 0: the description changed.
  EXPECT_TRUE(pub.skeleton().rest_learned());
  EXPECT_EQ(f.params & nn::kFrameModelsChanged, nn::kFrameModelsChanged);
  EXPECT_EQ(metrics.counters.natnet_server.frames, 1U);
}

TEST_F(NatNetPublisherTest, NamingCommandAppliesBeforeTheNextModelDef) {
  NatNetPublisher pub(io, metrics, config("4.1"), stream());
  send(pub, nn::Connect{});
  send(pub, nn::Request{"SetProperty,,Bone Naming Convention,2"});
  send(pub, nn::RequestModelDef{});
  const auto got = received();
  ASSERT_EQ(got.size(), 3U);
  nn::Message m;
  ASSERT_TRUE(nn::parse_message(got[1], nn::NatNetVersion{4, 1}, m).ok());
  ASSERT_TRUE(std::holds_alternative<nn::Response>(m));
  EXPECT_EQ(std::get<nn::Response>(m).as_int32(), 0);
  nn::ModelDef model;
  ASSERT_TRUE(nn::parse_model_def(got[2], nn::NatNetVersion{4, 1}, model).ok());
  ASSERT_EQ(model.descriptions.size(), 2U);
  EXPECT_EQ(std::get<nn::SkeletonDesc>(model.descriptions[1]).bones[13].name, "legik_LeftHip");
  EXPECT_EQ(std::get<nn::MarkerSetDesc>(model.descriptions[0]).markers, test::walk_trial().labels);
}

TEST_F(NatNetPublisherTest, GarbageIsCountedAndUnanswered) {
  NatNetPublisher pub(io, metrics, config(), stream());
  const std::array<std::byte, 3> junk{std::byte{7}, std::byte{0}, std::byte{9}};
  client.send_to(asio::buffer(junk), udp::endpoint(asio::ip::make_address_v4("127.0.0.1"),
                                                  pub.server().command_port()));
  send(pub, nn::Request{"Whatever"});
  const auto got = received();
  ASSERT_EQ(got.size(), 1U);  // only the request's RESPONSE
  EXPECT_EQ(id_of(got[0]), static_cast<std::uint16_t>(nn::MessageId::Response));
  EXPECT_EQ(metrics.counters.natnet_server.bad_requests, 1U);
  EXPECT_EQ(metrics.counters.natnet_server.requests, 1U);
}

TEST_F(NatNetPublisherTest, OneSkeletonPerSubjectNamedAfterIt) {
  NatNetOutputStream two = stream();
  two.chains = test::two_subject_chains();
  NatNetPublisher pub(io, metrics, config(), std::move(two));
  const nn::ModelDef model = pub.model_def();
  ASSERT_EQ(model.descriptions.size(), 3U);
  EXPECT_EQ(std::get<nn::MarkerSetDesc>(model.descriptions[0]).name, "legik");
  const auto& a = std::get<nn::SkeletonDesc>(model.descriptions[1]);
  const auto& b = std::get<nn::SkeletonDesc>(model.descriptions[2]);
  EXPECT_EQ(a.name, "A");
  EXPECT_EQ(a.id, 1);
  EXPECT_EQ(b.name, "B");
  EXPECT_EQ(b.id, 2);
  EXPECT_EQ(a.bones[0].name, "A_Hip");
  EXPECT_EQ(b.bones[13].name, "B_LThigh");

  send(pub, nn::Connect{});
  received();
  pub.publish(test::two_subject_frame(1, Vec3(2.0, 0.0, 0.0)));
  const auto got = received();
  ASSERT_EQ(got.size(), 1U);
  nn::Frame f;
  ASSERT_TRUE(nn::parse_frame(got[0], nn::NatNetVersion{3, 1}, f).ok());
  ASSERT_EQ(f.skeletons.size(), 2U);
  EXPECT_EQ(f.skeletons[0].id, 1);
  EXPECT_EQ(f.skeletons[1].id, 2);
  ASSERT_EQ(f.skeletons[1].bones.size(), 21U);
  EXPECT_EQ(f.skeletons[0].bones[0].id, (1 << 16) | 1);
  EXPECT_EQ(f.skeletons[1].bones[0].id, (2 << 16) | 1);
  // Local coordinates: the Hip is in the world; B's 2 m along the source's x (Motive x).
  EXPECT_NEAR(f.skeletons[1].bones[0].pos.x - f.skeletons[0].bones[0].pos.x, 2.0F, 1e-4F);
  EXPECT_TRUE(f.skeletons[1].bones[0].tracking_valid());
}

TEST_F(NatNetPublisherTest, ASubjectAddedLiveJoinsTheModelDefinition) {
  NatNetOutputStream one = stream();
  one.chains = test::two_subject_chains();
  one.chains.resize(2);  // A only
  NatNetPublisher pub(io, metrics, config(), std::move(one));
  send(pub, nn::Connect{});
  received();
  std::vector<std::vector<std::byte>> got;
  for (std::uint64_t s = 0; s < 120; ++s) {  // A's rest learnt, the flag gone (drained as it goes)
    pub.publish(test::walk_frame(s));
    got = received();
  }
  nn::Frame f;
  ASSERT_TRUE(nn::parse_frame(got.back(), nn::NatNetVersion{3, 1}, f).ok());
  ASSERT_EQ(f.skeletons.size(), 1U);
  EXPECT_EQ(f.params & nn::kFrameModelsChanged, 0);
  EXPECT_TRUE(pub.skeleton().rest_learned());

  StreamInfo info;
  info.chains = test::two_subject_chains();
  pub.on_stream_changed(info);
  ASSERT_EQ(pub.skeletons().size(), 2U);
  EXPECT_TRUE(pub.skeletons()[0].rest_learned());  // A keeps its id and rest pose
  EXPECT_EQ(pub.skeletons()[1].name(), "B");
  EXPECT_EQ(pub.skeletons()[1].id(), 2);
  pub.publish(test::two_subject_frame(120, Vec3(1.0, 0.0, 0.0)));
  got = received();
  ASSERT_EQ(got.size(), 1U);
  ASSERT_TRUE(nn::parse_frame(got[0], nn::NatNetVersion{3, 1}, f).ok());
  ASSERT_EQ(f.skeletons.size(), 2U);
  EXPECT_EQ(f.params & nn::kFrameModelsChanged, nn::kFrameModelsChanged);  // clients re-request
  send(pub, nn::RequestModelDef{});
  got = received();
  ASSERT_EQ(got.size(), 1U);
  nn::ModelDef model;
  ASSERT_TRUE(nn::parse_model_def(got[0], nn::NatNetVersion{3, 1}, model).ok());
  ASSERT_EQ(model.descriptions.size(), 3U);
  EXPECT_EQ(std::get<nn::SkeletonDesc>(model.descriptions[2]).name, "B");
  pub.publish(test::two_subject_frame(121, Vec3(1.0, 0.0, 0.0)));
  got = received();
  ASSERT_TRUE(nn::parse_frame(got.back(), nn::NatNetVersion{3, 1}, f).ok());
  EXPECT_EQ(f.params & nn::kFrameModelsChanged, 0);  // the MODELDEF went out
}

TEST_F(NatNetPublisherTest, PublishingTwoSkeletonsDoesNotAllocate) {
  NatNetOutputStream two = stream();
  two.chains = test::two_subject_chains();
  NatNetPublisher pub(io, metrics, config(), std::move(two));
  send(pub, nn::Connect{});
  for (std::uint64_t s = 0; s < 4; ++s) pub.publish(test::two_subject_frame(s, Vec3(1.0, 0.0, 0.0)));  // shapes settle
  const FrameRecord f = test::two_subject_frame(5, Vec3(1.0, 0.0, 0.0));
  std::size_t count = 0;
  {
    const test::AllocGuard guard;
    pub.publish(f);
    count = guard.count();
  }
  EXPECT_EQ(count, 0U);
  EXPECT_EQ(metrics.counters.natnet_server.frames, 5U);
}

TEST_F(NatNetPublisherTest, GrownMarkerLabelsJoinTheMarkerSet) {
  NatNetOutputStream s = stream();
  std::vector<std::string> labels = s.labels;
  s.labels.resize(labels.size() - 5);  // the source's first sets
  NatNetPublisher pub(io, metrics, config(), std::move(s));
  send(pub, nn::Connect{});
  received();
  pub.publish(test::walk_frame(0));
  pub.publish(test::walk_frame(1));
  auto got = received();
  nn::Frame f;
  ASSERT_TRUE(nn::parse_frame(got.back(), nn::NatNetVersion{3, 1}, f).ok());
  ASSERT_EQ(f.marker_sets.size(), 1U);
  EXPECT_EQ(f.marker_sets[0].markers.size(), labels.size() - 5);  // as the MODELDEF says
  pub.set_marker_labels(labels);
  EXPECT_EQ(std::get<nn::MarkerSetDesc>(pub.model_def().descriptions[0]).markers, labels);
  pub.publish(test::walk_frame(2));
  got = received();
  ASSERT_TRUE(nn::parse_frame(got.back(), nn::NatNetVersion{3, 1}, f).ok());
  EXPECT_EQ(f.marker_sets[0].markers.size(), labels.size());
  EXPECT_EQ(f.params & nn::kFrameModelsChanged, nn::kFrameModelsChanged);
}

TEST_F(NatNetPublisherTest, PublishDoesNotAllocateAndItsCostIsSmall) {
  NatNetPublisher pub(io, metrics, config(), stream());
  send(pub, nn::Connect{});
  for (std::uint64_t s = 0; s < 4; ++s) pub.publish(test::walk_frame(s));  // shapes settle
  std::vector<FrameRecord> frames;
  for (std::uint64_t s = 0; s < 200; ++s) frames.push_back(test::walk_frame(s));
  std::size_t count = 0;
  {
    const test::AllocGuard guard;
    pub.publish(frames[5]);
    count = guard.count();
  }
  EXPECT_EQ(count, 0U);
  std::vector<double> us;
  for (int round = 0; round < 10; ++round) {
    for (const FrameRecord& f : frames) {
      const auto t0 = std::chrono::steady_clock::now();
      pub.publish(f);
      us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
    received();  // drain
  }
  std::sort(us.begin(), us.end());
  const double p50 = us[us.size() / 2];
  const double p99 = us[us.size() * 99 / 100];
  std::printf("NatNet publish (one unicast client, 25 markers + 21 bones, NatNet 3.1): p50 %.1f us, p99 %.1f us\n",
              p50, p99);
  RecordProperty("publish_p50_us", std::to_string(p50));
  EXPECT_LT(p50, 1000.0);  // a sanity bound (the figure is printed; shared CI machines vary)
}

}  // namespace
}  // namespace legik::server
