// `legik natnet dump`: runs the built CLI on the shared packets and checks its JSON.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/support/test_data.hpp"

namespace legik {
namespace {

struct RunResult {
  int status = -1;
  std::string out;
};

RunResult run(const std::string& args) {
  const std::string command = test::cli_path().string() + " " + args + " 2>&1";
  RunResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe) != nullptr) r.out += buf.data();
  r.status = pclose(pipe);
  return r;
}

nlohmann::json dump_json(const std::string& args) {
  const RunResult r = run("natnet dump --json " + args);
  EXPECT_EQ(r.status, 0) << r.out;
  return nlohmann::json::parse(r.out);
}

TEST(CmdNatnetDump, FrameV3Json) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto j = dump_json((data / "natnet/python_natnet/mocapframe_packet_v3.bin").string());
  EXPECT_EQ(j["message"], "frame_of_data");
  EXPECT_EQ(j["frame_number"], 162734);
  EXPECT_EQ(j["marker_sets"].size(), 0U);
  ASSERT_EQ(j["other_markers"].size(), 5U);
  EXPECT_NEAR(j["other_markers"][0][0].get<double>(), 0.127216, 1e-6);
  ASSERT_EQ(j["rigid_bodies"].size(), 1U);
  const auto& rb = j["rigid_bodies"][0];
  EXPECT_EQ(rb["id"], 2);
  EXPECT_NEAR(rb["pos"][1].get<double>(), 1.4471314, 1e-7);
  EXPECT_NEAR(rb["quat"][3].get<double>(), -0.8573577, 1e-7);
  EXPECT_NEAR(rb["mean_error"].get<double>(), 0.0005152203, 1e-10);
  EXPECT_EQ(rb["tracking_valid"], true);
  ASSERT_EQ(j["labeled_markers"].size(), 6U);
  const auto& m5 = j["labeled_markers"][5];
  EXPECT_EQ(m5["model_id"], 0);
  EXPECT_EQ(m5["marker_id"], 50007);
  EXPECT_NEAR(m5["size"].get<double>(), 0.02015734, 1e-8);
  EXPECT_NEAR(m5["residual"].get<double>(), 0.0005593782, 2e-10);
  EXPECT_NEAR(j["timestamp"].get<double>(), 1356.1166666666666, 1e-9);
}

TEST(CmdNatnetDump, FrameV29WithVersionAndMarkerSets) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto j =
      dump_json("--version 2.9 " + (data / "natnet/optirx/frame-motive-1.9.0-001.bin").string());
  EXPECT_EQ(j["frame_number"], 11823217);
  ASSERT_EQ(j["marker_sets"].size(), 2U);
  EXPECT_EQ(j["marker_sets"][0]["name"], "Triangle");
  EXPECT_NEAR(j["marker_sets"][0]["markers"][0][0].get<double>(), 0.344206, 1e-4);
  EXPECT_EQ(j["labeled_markers"][0]["model_id"], 2);
}

TEST(CmdNatnetDump, ServerInfoCarriesItsOwnVersion) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto j = dump_json("--version 2.5 " +
                           (data / "natnet/python_natnet/serverinfo_packet_v3.bin").string());
  EXPECT_EQ(j["message"], "server_info");
  EXPECT_EQ(j["app_name"], "Motive");
  EXPECT_EQ(j["app_version"], "2.1.0.0");
  EXPECT_EQ(j["natnet_version"], "3.0.0.0");
  EXPECT_EQ(j["data_port"], 1511);
  EXPECT_EQ(j["multicast_address"], "239.255.42.99");
}

TEST(CmdNatnetDump, ModelDefJson) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto j = dump_json((data / "natnet/python_natnet/modeldef_packet_v3.bin").string());
  EXPECT_EQ(j["message"], "model_def");
  ASSERT_EQ(j["descriptions"].size(), 3U);
  EXPECT_EQ(j["descriptions"][0]["type"], "rigid_body");
  EXPECT_EQ(j["descriptions"][1]["markers"][4], "Marker5");
}

TEST(CmdNatnetDump, ErrorsNameFileOffsetAndCause) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto frame25 = (data / "natnet/optirx/frame-motive-1.5.0-001.bin").string();
  RunResult r = run("natnet dump " + frame25);  // a 2.5 frame read as 3.0
  EXPECT_EQ(WEXITSTATUS(r.status), 2);
  EXPECT_NE(r.out.find(frame25 + ": at byte "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("NatNet 3.0"), std::string::npos) << r.out;
  r = run("natnet dump --version 3 " + frame25);
  EXPECT_EQ(WEXITSTATUS(r.status), 2);
  EXPECT_NE(r.out.find("--version"), std::string::npos) << r.out;
  r = run("natnet dump /nonexistent/packet.bin");
  EXPECT_EQ(WEXITSTATUS(r.status), 2);
  EXPECT_NE(r.out.find("/nonexistent/packet.bin: cannot open"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace legik
