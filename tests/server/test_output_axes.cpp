#include "server/output_axes.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config/config_error.hpp"
#include "server/app.hpp"
#include "server/pipeline.hpp"
#include "server/result_json.hpp"
#include "server/server_config.hpp"
#include "tests/server/stream_fixture.hpp"
#include "tests/support/recording_publisher.hpp"

namespace legik::server {
namespace {

using nlohmann::json;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

void expect_vec(const Vec3& got, const Vec3& want) {
  EXPECT_NEAR((got - want).norm(), 0.0, 1e-12) << "got " << got.transpose() << ", want " << want.transpose();
}

// A solved chain through `points` (measured = the points themselves).
ChainFrame chain_through(std::initializer_list<Vec3> points) {
  ChainFrame c;
  c.status = SolveStatus::Converged;
  for (const Vec3& p : points) {
    c.pos[c.joint_count] = p;
    c.measured[c.joint_count] = p;
    ++c.joint_count;
  }
  return c;
}

TEST(OutputAxes, ParsesOnlyTheProtocolsUpNames) {
  EXPECT_EQ(parse_up_axis("+y"), UpAxis::Y);
  EXPECT_EQ(parse_up_axis("+z"), UpAxis::Z);
  EXPECT_FALSE(parse_up_axis("y").has_value());
  EXPECT_FALSE(parse_up_axis("-z").has_value());
  EXPECT_FALSE(parse_up_axis("").has_value());
  EXPECT_EQ(to_string(UpAxis::Y), "+y");
  EXPECT_EQ(to_string(UpAxis::Z), "+z");
}

TEST(OutputAxes, ZUpToYUpKeepsXAndTurnsUpIntoY) {
  const Mat3 r = up_rotation(UpAxis::Z, UpAxis::Y);
  expect_vec(r * Vec3(1, 2, 3), Vec3(1, 3, -2));
  expect_vec(r * Vec3::UnitZ(), Vec3::UnitY());  // up stays up
  expect_vec(up_rotation(UpAxis::Y, UpAxis::Z) * Vec3(1, 2, 3), Vec3(1, -3, 2));
  expect_vec(up_rotation(UpAxis::Y, UpAxis::Z) * Vec3::UnitY(), Vec3::UnitZ());
  // Proper rotations (right-handed stays right-handed), inverse of each other.
  EXPECT_NEAR(r.determinant(), 1.0, 1e-15);
  EXPECT_TRUE((r * r.transpose()).isIdentity(1e-15));
  EXPECT_TRUE((up_rotation(UpAxis::Y, UpAxis::Z) * r).isIdentity(1e-15));
  EXPECT_TRUE(up_rotation(UpAxis::Z, UpAxis::Z).isIdentity(0.0));
  EXPECT_TRUE(up_rotation(UpAxis::Y, UpAxis::Y).isIdentity(0.0));
}

TEST(OutputAxes, RotatesJointsAndMarkersAndKeepsMissingMarkersMissing) {
  std::vector<ChainFrame> chains{chain_through({{0.1, 0.2, 0.9}, {0.1, 0.25, 0.5}})};
  chains[0].measured[1] = Vec3::Constant(kNan);
  rotate_positions(up_rotation(UpAxis::Z, UpAxis::Y), chains);
  expect_vec(chains[0].pos[0], Vec3(0.1, 0.9, -0.2));
  expect_vec(chains[0].pos[1], Vec3(0.1, 0.5, -0.25));
  expect_vec(chains[0].measured[0], Vec3(0.1, 0.9, -0.2));
  EXPECT_FALSE(chains[0].measured[1].allFinite());
}

TEST(SegmentOrientation, AlignedChainGivesTheIdentityAndABoneTiltedBy45Degrees) {
  // Segment 0 runs along +y and bends toward +z: its bend axis is +x, so its frame is the world's.
  ChainFrame c = chain_through({{0, 0, 0}, {0, 1, 0}, {0, 1.5, 0.5}});
  fill_segment_orientations(c);
  EXPECT_NEAR(c.quat[0].angularDistance(Quat::Identity()), 0.0, 1e-12);
  // Segment 1 runs along (0, 1, 1)/√2: a +45° turn about x.
  const Quat want(Eigen::AngleAxisd(M_PI / 4.0, Vec3::UnitX()));
  EXPECT_NEAR(c.quat[1].angularDistance(want), 0.0, 1e-12);
  EXPECT_NEAR(c.quat[1].x(), std::sin(M_PI / 8.0), 1e-12);
  EXPECT_NEAR(c.quat[1].w(), std::cos(M_PI / 8.0), 1e-12);
  EXPECT_FALSE(c.quat[2].coeffs().allFinite());  // no segment starts at the tip
}

TEST(SegmentOrientation, LegWithABentKneeHasYAlongEachBoneAndOneBendAxis) {
  // Z up: hip above the knee, shank swung back (-x) at the knee, foot forward from the heel.
  ChainFrame c = chain_through({{0, 0.1, 1.0}, {0, 0.1, 0.5}, {-0.3, 0.1, 0.1}, {-0.1, 0.1, 0.05}});
  fill_segment_orientations(c);
  const Vec3 bend_axis = Vec3::UnitY();  // (0,0,-0.5) x (-0.3,0,-0.4) points to +y
  for (std::size_t j = 0; j < 3; ++j) {
    const Vec3 bone = (c.pos[j + 1] - c.pos[j]).normalized();
    ASSERT_TRUE(c.quat[j].coeffs().allFinite()) << j;
    expect_vec(c.quat[j] * Vec3::UnitY(), bone);
    expect_vec(c.quat[j] * Vec3::UnitX(), bend_axis);  // planar chain: the same axis for all
    expect_vec(c.quat[j] * Vec3::UnitZ(), bend_axis.cross(bone));
    EXPECT_NEAR(c.quat[j].norm(), 1.0, 1e-12);
  }
  // The thigh points straight down: local z (x × y) is world -x... (+y) × (-z) = -x.
  expect_vec(c.quat[0] * Vec3::UnitZ(), -Vec3::UnitX());
}

TEST(SegmentOrientation, NoneForAStraightChainOrAnUnsolvedOne) {
  ChainFrame straight = chain_through({{0, 0, 1}, {0, 0, 0.5}, {0, 0, 0}});
  fill_segment_orientations(straight);
  for (std::size_t j = 0; j < 3; ++j) EXPECT_FALSE(straight.quat[j].coeffs().allFinite()) << j;
  ChainFrame unsolved = chain_through({{0, 0, 0}, {0, 1, 0}, {0, 1.5, 0.5}});
  unsolved.status = SolveStatus::InvalidInput;
  fill_segment_orientations(unsolved);
  EXPECT_FALSE(unsolved.quat[0].coeffs().allFinite());
}

TEST(SegmentOrientation, FollowsTheOutputAxes) {
  std::vector<ChainFrame> chains{chain_through({{0, 0.1, 1.0}, {0.05, 0.1, 0.5}, {-0.3, 0.12, 0.1}})};
  fill_segment_orientations(chains[0]);
  const Quat before = chains[0].quat[0];
  const Mat3 r = up_rotation(UpAxis::Z, UpAxis::Y);
  rotate_positions(r, chains);
  fill_segment_orientations(chains[0]);
  EXPECT_NEAR(chains[0].quat[0].angularDistance(Quat(r) * before), 0.0, 1e-12);
}

TEST(SegmentOrientation, SentOnlyToClientsThatListTheField) {
  const StreamInfo info = test::two_chain_stream();
  FrameRecord f = test::sample_frame(1);
  f.chains[0] = chain_through({{0, 0, 0}, {0, 1, 0}, {0, 1.5, 0.5}, {0, 2, 0.5}});
  fill_segment_orientations(f.chains[0]);
  FrameWriter w;
  const json plain = json::parse(w.write(f, info, default_subscription(info)));
  EXPECT_FALSE(plain["chains"][0]["joints"][0].contains("quat_xyzw"));

  std::string error;
  const auto sub = parse_subscribe(R"({"op":"subscribe","fields":["pos","quat_xyzw"]})", info, error);
  ASSERT_TRUE(sub.has_value()) << error;
  const json j = json::parse(w.write(f, info, *sub));
  const json& joints = j["chains"][0]["joints"];
  EXPECT_EQ(joints[0]["quat_xyzw"], json::array({0.0, 0.0, 0.0, 1.0}));
  EXPECT_NEAR(joints[1]["quat_xyzw"][0].get<double>(), std::sin(M_PI / 8.0), 5e-7);  // 6 decimals
  EXPECT_TRUE(joints[3]["quat_xyzw"].is_null());      // the tip
  EXPECT_FALSE(joints[0].contains("measured"));
  EXPECT_EQ(json::parse(subscribed_message(*sub, info))["fields"], json::array({"pos", "quat_xyzw"}));
  EXPECT_FALSE(parse_subscribe(R"({"fields":["quat"]})", info, error).has_value());
  EXPECT_NE(error.find("quat_xyzw"), std::string::npos) << error;
}

TEST(OutputAxes, PipelinePublishesPositionsInTheOutputAxesWithOrientations) {
  asio::io_context io;
  Metrics metrics;
  test::CopyingSolver solver{1, 3};
  test::RecordingPublisher out;
  Pipeline pipeline{solver, metrics, PipelineOptions{1e6, up_rotation(UpAxis::Z, UpAxis::Y)}};
  pipeline.add_publisher(out);
  const std::vector<Marker> m = {{0.0, 0.1, 1.0}, {0.0, 0.1, 0.5}, {-0.3, 0.1, 0.1}};
  SourceFrame f;
  f.markers = m;
  f.rx_ns = realtime_ns();
  pipeline.on_frame(f);
  ASSERT_EQ(out.frames.size(), 1u);
  const ChainFrame& c = out.frames[0].chains[0];
  expect_vec(c.pos[0], Vec3(0.0, 1.0, -0.1));     // Z-up hip, 1 m high, is 1 m up in Y
  expect_vec(c.measured[2], Vec3(-0.3, 0.1, -0.1));
  expect_vec(c.quat[0] * Vec3::UnitY(), -Vec3::UnitY());  // the thigh points down in Y-up axes
}

TEST(OutputAxes, ConfigKeyAndHelloUp) {
  EXPECT_EQ(parse_server_config("{}").outputs.up, "source");
  EXPECT_EQ(parse_server_config(R"({"outputs":{"up":"+y"}})").outputs.up, "+y");
  try {
    (void)parse_server_config(R"({"outputs":{"up":"y"}})");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "/outputs/up: unknown value \"y\" (expected one of: source, +y, +z)");
  }
  ServerConfig config = parse_server_config(
      R"({"source":{"synthetic":{"seconds":2}},"outputs":{"listen":"127.0.0.1:0"},"logging":{"level":"off"}})");
  EXPECT_EQ(App(config).info().up, "+z");  // the synthetic trial's own axes
  config.outputs.up = "+y";
  EXPECT_EQ(App(config).info().up, "+y");
  EXPECT_EQ(json::parse(hello_message(App(config).info(), "legikd"))["up"], "+y");
}

}  // namespace
}  // namespace legik::server
