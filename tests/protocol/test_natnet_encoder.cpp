#include "protocol/natnet_encoder.hpp"

#include <gtest/gtest.h>

#include <set>

#include "protocol/natnet_parser.hpp"
#include "tests/support/byte_files.hpp"
#include "tests/support/test_data.hpp"

namespace legik::natnet {
namespace {

using test::read_bytes;

constexpr NatNetVersion k30{3, 0};

TEST(NatNetEncoder, MocapFrameV3IsByteExact) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto file = read_bytes(data / "natnet/python_natnet/mocapframe_packet_v3.bin");
  Frame decoded;
  ASSERT_TRUE(parse_frame(file, k30, decoded).ok());
  std::vector<std::byte> out;
  ASSERT_FALSE(encode_frame(decoded, k30, out));
  EXPECT_EQ(out, file);

  // A reused output buffer and a fresh Frame give the same bytes again.
  Frame copy = decoded;
  ASSERT_FALSE(encode_frame(copy, k30, out));
  EXPECT_EQ(out, file);
}

TEST(NatNetEncoder, ModelDefV3IsByteExactFromManifestValues) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto file = read_bytes(data / "natnet/python_natnet/modeldef_packet_v3.bin");
  RigidBodyDesc rb;
  rb.name = "RaceQuad";
  rb.id = 2;
  rb.parent_id = -1;
  rb.marker_offsets = {{0.16115899F, 0.0350516F, -0.0321813F},
                       {-0.030819F, 0.0397819F, -0.0219901F},
                       {0.18753099F, -0.0333833F, 0.148081F},
                       {-0.0748715F, 6.68607e-05F, 0.0329233F},
                       {-0.0580382F, -0.0319419F, -0.136807F}};
  rb.active_labels = {0, 0, 0, 0, 0};
  ModelDef model;
  model.descriptions.emplace_back(rb);
  model.descriptions.emplace_back(
      MarkerSetDesc{"RaceQuad", {"Marker1", "Marker2", "Marker3", "Marker4", "Marker5"}});
  model.descriptions.emplace_back(MarkerSetDesc{
      "all", {"RaceQuad_1", "RaceQuad_2", "RaceQuad_3", "RaceQuad_4", "RaceQuad_5"}});
  std::vector<std::byte> out;
  ASSERT_FALSE(encode_model_def(model, k30, out));
  EXPECT_EQ(out, file);
}

//! Every shared packet re-encodes to its own bytes, except the SERVERINFO packets whose name
//! field carries garbage after the NUL (Motive does not clear it; we write zeros).
TEST(NatNetEncoder, EveryCapturedPacketReencodesExactly) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const std::set<std::string> garbage_after_name{"serverinfo_packet_v3.bin",
                                                 "pcap019-msg100-unrecognized-request-reply.bin"};
  int checked = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(data / "natnet")) {
    if (entry.path().extension() != ".bin") continue;
    const std::string name = entry.path().filename().string();
    NatNetVersion v = k30;
    if (name.find("motive-1.5") != std::string::npos) v = {2, 5};
    if (name.find("motive-1.7") != std::string::npos) v = {2, 7};
    if (name.find("motive-1.9") != std::string::npos) v = {2, 9};
    const auto file = read_bytes(entry.path());
    Message m;
    ASSERT_TRUE(parse_message(file, v, m).ok()) << name;
    std::vector<std::byte> out;
    ASSERT_FALSE(encode_message(m, v, out)) << name;
    if (garbage_after_name.count(name) == 0 || std::holds_alternative<UnrecognizedRequest>(m)) {
      EXPECT_EQ(out, file) << name;
    } else {
      EXPECT_EQ(out.size(), file.size()) << name;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 25);
}

TEST(NatNetEncoder, RejectsWhatCannotBeEncoded) {
  std::vector<std::byte> out;
  Frame f;
  f.marker_sets.push_back({std::string("a\0b", 3), {}});
  EXPECT_EQ(encode_frame(f, k30, out), NatNetError::InconsistentData);
  Frame g;
  g.rigid_bodies.resize(1);
  g.rigid_bodies[0].markers.resize(2);
  g.rigid_bodies[0].marker_ids.resize(1);
  EXPECT_EQ(encode_frame(g, {2, 9}, out), NatNetError::InconsistentData);
  EXPECT_FALSE(encode_frame(g, k30, out));  // 3.0 has no per-RB markers: nothing inconsistent
  Frame big;
  big.other_markers.resize(6000);  // 72 000 bytes
  EXPECT_EQ(encode_frame(big, k30, out), NatNetError::PayloadTooLarge);
  EXPECT_EQ(encode_frame(Frame{}, {1, 9}, out), NatNetError::UnsupportedVersion);
  EXPECT_EQ(encode_frame(Frame{}, {5, 0}, out), NatNetError::UnsupportedVersion);
}

}  // namespace
}  // namespace legik::natnet
