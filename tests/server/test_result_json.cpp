#include "server/result_json.hpp"

#include <limits>
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/server/stream_fixture.hpp"
#include "tests/support/alloc_guard.hpp"

namespace legik::server {
namespace {

using nlohmann::json;

json frame_json(const FrameRecord& f, const StreamInfo& info, const Subscription& sub) {
  FrameWriter w;
  return json::parse(w.write(f, info, sub));
}

TEST(ResultJson, FrameNamesTheAlgorithmOfTheStreamInfoNow) {
  StreamInfo info = test::two_chain_stream();
  info.chains[1].algorithm = "ccd";  // what a live set_algorithm does to the app's stream info
  info.chains[1].variant = "constrained";
  const json j = frame_json(test::sample_frame(1), info, default_subscription(info));
  EXPECT_EQ(j["chains"][0]["algorithm"], "fabrik");
  EXPECT_EQ(j["chains"][1]["algorithm"], "ccd");
  EXPECT_EQ(j["chains"][1]["variant"], "constrained");
}

TEST(ResultJson, FrameHasTheProtocolSchema) {
  const StreamInfo info = test::two_chain_stream();
  const json j = frame_json(test::sample_frame(7), info, default_subscription(info));
  EXPECT_EQ(j["op"], "frame");
  EXPECT_EQ(j["seq"], 7);
  EXPECT_EQ(j["source_frame"], 107);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["t"]["capture_ns"], 1000);
  EXPECT_EQ(j["t"]["rx_ns"], 1000);
  EXPECT_EQ(j["t"]["solved_ns"], 2000);
  EXPECT_EQ(j["t"]["pub_ns"], 3000);
  EXPECT_DOUBLE_EQ(j["lat_us"]["solve"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(j["lat_us"]["total"].get<double>(), 2.0);
  ASSERT_EQ(j["chains"].size(), 2u);
  const json& left = j["chains"][0];
  EXPECT_EQ(left["name"], "left");
  EXPECT_EQ(left["algorithm"], "fabrik");
  EXPECT_EQ(left["variant"], "unconstrained");
  EXPECT_EQ(left["status"], "converged");
  EXPECT_EQ(left["iterations"], 3);
  EXPECT_DOUBLE_EQ(left["residual_m"].get<double>(), 1e-5);
  ASSERT_EQ(left["joints"].size(), 4u);
  const json& knee = left["joints"][1];
  EXPECT_EQ(knee["name"], "LKNE");
  EXPECT_EQ(knee["pos"], json::array({0.0, 1.0, 0.007}));
  EXPECT_EQ(knee["measured"], json::array({0.0, 1.0, 0.007 + 0.01}));
  EXPECT_NEAR(knee["err_m"].get<double>(), 0.01, 1e-12);
}

TEST(ResultJson, ErrorIsMeasuredFromTheModelsMarkerEstimateWhenItHasOne) {
  // The tracked model predicts the knee marker apart from the solved knee joint: err_m compares
  // that estimate with the marker (as legik solve's metrics do), while pos stays the joint.
  const StreamInfo info = test::two_chain_stream();
  FrameRecord f = test::sample_frame(1);
  f.chains[0].estimate[1] = f.chains[0].measured[1] + Vec3(0.003, 0.0, 0.004);
  const json j = frame_json(f, info, default_subscription(info));
  const json& knee = j["chains"][0]["joints"][1];
  const Vec3& joint = f.chains[0].pos[1];
  EXPECT_EQ(knee["pos"], json::array({joint.x(), joint.y(), joint.z()}));
  EXPECT_NEAR(knee["err_m"].get<double>(), 0.005, 1e-12);
  // Without an estimate (NaN) the joint itself is compared.
  EXPECT_NEAR(j["chains"][1]["joints"][1]["err_m"].get<double>(), 0.01, 1e-12);
}

TEST(ResultJson, PositionsAreGivenToTheMicrometre) {
  const StreamInfo info = test::two_chain_stream();
  FrameRecord f = test::sample_frame(1);
  f.chains[0].pos[1] = Vec3(0.1 + 0.2, 1.0 / 3.0, -123.456789012345678);
  f.chains[0].pos[2] = Vec3(-0.0000004, 2.5, 1e10);  // rounds to 0 from below; beyond 9e9
  FrameWriter w;
  const std::string text(w.write(f, info, default_subscription(info)));
  EXPECT_NE(text.find("\"pos\":[0.3,0.333333,-123.456789]"), std::string::npos) << text;
  EXPECT_NE(text.find("\"pos\":[0,2.5,10000000000]"), std::string::npos) << text;
  const json j = json::parse(text);
  const json& pos = j["chains"][0]["joints"][1]["pos"];
  EXPECT_NEAR(pos[0].get<double>(), 0.1 + 0.2, 5e-7);
  EXPECT_NEAR(pos[1].get<double>(), 1.0 / 3.0, 5e-7);
  EXPECT_NEAR(pos[2].get<double>(), -123.456789012345678, 5e-7);
  EXPECT_EQ(j["chains"][0]["joints"][2]["pos"][2].get<double>(), 1e10);
}

TEST(ResultJson, MicroNumbersRoundHalfAwayFromZeroAndDropTrailingZeros) {
  const auto micro = [](double v) {
    fmt::memory_buffer out;
    append_json_micro(out, v);
    return fmt::to_string(out);
  };
  const std::pair<double, const char*> cases[] = {
      {0.0, "0"},
      {-0.0, "0"},
      {1.0, "1"},
      {-1.5, "-1.5"},
      {0.007, "0.007"},
      {0.0000015, "0.000002"},
      {-0.0000015, "-0.000002"},
      {0.00000049, "0"},
      {-0.00000049, "0"},
      {0.9999996, "1"},
      {-2.0000004, "-2"},
      {1234.5678905, "1234.567891"},
      {8999999999.25, "8999999999.25"},
      {std::numeric_limits<double>::quiet_NaN(), "null"},
      {-std::numeric_limits<double>::infinity(), "null"},
  };
  for (const auto& [v, want] : cases) EXPECT_EQ(micro(v), want) << v;
  // Every value on a grid of 1 mm steps from -3 m to 3 m, and some in between, reads back within
  // half a micrometre.
  for (int i = -3000; i <= 3000; ++i) {
    for (const double v : {i * 1e-3, i * 1e-3 + 1.0 / 3.0e4, i * 1e-3 - 7.77e-7}) {
      const std::string text = micro(v);
      EXPECT_NEAR(std::stod(text), v, 5e-7 + 1e-12) << text;
      EXPECT_LE(text.size(), 10u) << text;
    }
  }
}

TEST(ResultJson, UnseenMarkerIsNullAndMissingChainHasNullJoints) {
  const StreamInfo info = test::two_chain_stream();
  FrameRecord f = test::sample_frame(2);
  f.chains[0].status = SolveStatus::InvalidInput;
  f.status = FrameStatus::Partial;
  const json j = frame_json(f, info, default_subscription(info));
  EXPECT_EQ(j["status"], "partial");
  const json& left = j["chains"][0];
  EXPECT_EQ(left["status"], "missing_input");
  EXPECT_TRUE(left["residual_m"].is_null());
  for (const json& joint : left["joints"]) {
    EXPECT_TRUE(joint["pos"].is_null());
    EXPECT_TRUE(joint["err_m"].is_null());
    EXPECT_FALSE(joint["measured"].is_null());  // the marker was still seen
  }
  const json& heel = j["chains"][1]["joints"][2];
  EXPECT_EQ(heel["name"], "RHEE");
  EXPECT_TRUE(heel["measured"].is_null());
  EXPECT_TRUE(heel["err_m"].is_null());
  EXPECT_FALSE(heel["pos"].is_null());
}

TEST(ResultJson, SubscriptionFiltersChainsJointsAndFields) {
  const StreamInfo info = test::two_chain_stream();
  std::string error;
  const auto sub = parse_subscribe(
      R"({"op":"subscribe","chains":["right"],"joints":["RKNE","RTOE"],"fields":["pos"]})", info,
      error);
  ASSERT_TRUE(sub) << error;
  const json j = frame_json(test::sample_frame(3), info, *sub);
  ASSERT_EQ(j["chains"].size(), 1u);
  EXPECT_EQ(j["chains"][0]["name"], "right");
  const json& joints = j["chains"][0]["joints"];
  ASSERT_EQ(joints.size(), 2u);
  EXPECT_EQ(joints[0]["name"], "RKNE");
  EXPECT_EQ(joints[1]["name"], "RTOE");
  EXPECT_TRUE(joints[0].contains("pos"));
  EXPECT_FALSE(joints[0].contains("measured"));
  EXPECT_FALSE(joints[0].contains("err_m"));
}

TEST(ResultJson, NamesAreEscaped) {
  StreamInfo info = test::two_chain_stream();
  info.chains[0].joints[1] = "L\"K\\N\nE";
  const json j = frame_json(test::sample_frame(0), info, default_subscription(info));
  EXPECT_EQ(j["chains"][0]["joints"][1]["name"], "L\"K\\N\nE");
}

TEST(ResultJson, NonFiniteNumbersAreNull) {
  const StreamInfo info = test::two_chain_stream();
  FrameRecord f = test::sample_frame(0);
  f.total_us = std::numeric_limits<double>::infinity();
  const json j = frame_json(f, info, default_subscription(info));
  EXPECT_TRUE(j["lat_us"]["total"].is_null());
}

TEST(ResultJson, WritingAFrameAllocatesNothingAfterWarmUp) {
  const StreamInfo info = test::two_chain_stream();
  const Subscription sub = default_subscription(info);
  FrameWriter w;
  FrameRecord f = test::sample_frame(1);
  f.chains[0].pos[0] = Vec3(-1.234567890123456, -2.345678901234567, -3.456789012345678);
  (void)w.write(f, info, sub);  // warm-up: the buffer grows to its size here
  std::size_t bytes = 0;
  test::AllocGuard guard;
  for (std::uint64_t s = 0; s < 1000; ++s) {
    f.seq = s;
    bytes += w.write(f, info, sub).size();
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GT(bytes, 1000u);
}

TEST(ResultJson, HelloDescribesTheSession) {
  const StreamInfo info = test::two_chain_stream(100.0);
  const json j = json::parse(hello_message(info, "legikd 0.1.0"));
  EXPECT_EQ(j["op"], "hello");
  EXPECT_EQ(j["schema"], "legik/1");
  EXPECT_EQ(j["server"], "legikd 0.1.0");
  EXPECT_EQ(j["session"], "test-session");
  EXPECT_EQ(j["source"]["kind"], "synthetic");
  EXPECT_DOUBLE_EQ(j["source"]["rate_hz"].get<double>(), 100.0);
  EXPECT_EQ(j["up"], "+z");
  EXPECT_EQ(j["units"], "m");
  ASSERT_EQ(j["chains"].size(), 2u);
  EXPECT_EQ(j["chains"][1]["name"], "right");
  EXPECT_EQ(j["chains"][1]["joints"], json::array({"RASI", "RKNE", "RHEE", "RTOE"}));
  EXPECT_EQ(j["chains"][1]["inputs"], json::array({"RASI", "RTOE"}));
}

TEST(ResultJson, SubscribedAndErrorMessages) {
  const StreamInfo info = test::two_chain_stream(120.0);
  std::string error;
  const auto sub = parse_subscribe(R"({"op":"subscribe","rate_hz":60,"chains":["left"]})", info, error);
  ASSERT_TRUE(sub) << error;
  const json s = json::parse(subscribed_message(*sub, info));
  EXPECT_EQ(s["op"], "subscribed");
  EXPECT_DOUBLE_EQ(s["rate_hz"].get<double>(), 60.0);
  EXPECT_EQ(s["divisor"], 2);
  EXPECT_EQ(s["chains"], json::array({"left"}));
  EXPECT_EQ(s["fields"], json::array({"pos", "measured", "err_m"}));
  const json e = json::parse(error_message("bad_request", "unknown chain 'x'"));
  EXPECT_EQ(e["op"], "error");
  EXPECT_EQ(e["code"], "bad_request");
  EXPECT_EQ(e["message"], "unknown chain 'x'");
}

}  // namespace
}  // namespace legik::server
