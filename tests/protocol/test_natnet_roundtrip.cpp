// Seeded property tests: random messages → encode → parse → equal, for every stream version.
// LEGIK_PROPERTY_COUNT scales the number of cases per version (default 100).
#include "protocol/natnet_encoder.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "protocol/natnet_parser.hpp"
#include "tests/support/natnet_random.hpp"

namespace legik::natnet {
namespace {

int property_count() {
  const char* env = std::getenv("LEGIK_PROPERTY_COUNT");
  return env != nullptr ? std::max(1, std::atoi(env)) : 100;
}

const std::vector<NatNetVersion> kVersions{{2, 0}, {2, 1}, {2, 3}, {2, 5}, {2, 6},
                                           {2, 7}, {2, 9}, {2, 10}, {2, 11}, {3, 0},
                                           {3, 1}, {4, 0}, {4, 1}, {4, 2}, {4, 4}};

class NatNetRoundTrip : public ::testing::TestWithParam<NatNetVersion> {};

TEST_P(NatNetRoundTrip, RandomFramesSurviveEncodeThenParse) {
  const NatNetVersion v = GetParam();
  std::mt19937 rng(20261213U + v.major * 100U + v.minor);
  std::vector<std::byte> bytes;
  Frame parsed;  // reused: the parser must leave no stale data from the previous frame
  for (int i = 0; i < property_count(); ++i) {
    const Frame frame = test::random_frame(rng, v);
    ASSERT_FALSE(encode_frame(frame, v, bytes)) << "case " << i;
    const ParseResult r = parse_frame(bytes, v, parsed, ParseMode::Strict);
    ASSERT_TRUE(r.ok()) << "case " << i << ": " << r.error.message();
    ASSERT_EQ(r.consumed + 4, bytes.size());
    ASSERT_EQ(parsed, frame) << "case " << i << " version " << v.to_string();
  }
}

TEST_P(NatNetRoundTrip, RandomModelDefsSurviveEncodeThenParse) {
  const NatNetVersion v = GetParam();
  std::mt19937 rng(777U + v.major * 100U + v.minor);
  std::vector<std::byte> bytes;
  for (int i = 0; i < property_count(); ++i) {
    const ModelDef model = test::random_model_def(rng, v);
    ASSERT_FALSE(encode_model_def(model, v, bytes)) << "case " << i;
    ModelDef parsed;
    const ParseResult r = parse_model_def(bytes, v, parsed, ParseMode::Strict);
    ASSERT_TRUE(r.ok()) << "case " << i << ": " << r.error.message();
    ASSERT_EQ(parsed, model) << "case " << i << " version " << v.to_string();
  }
}

TEST_P(NatNetRoundTrip, RandomCommandMessagesSurviveEncodeThenParse) {
  const NatNetVersion v = GetParam();
  std::mt19937 rng(4242U + v.major * 100U + v.minor);
  std::vector<std::byte> bytes;
  for (int i = 0; i < property_count(); ++i) {
    const Message message = test::random_command_message(rng);
    ASSERT_FALSE(encode_message(message, v, bytes)) << "case " << i;
    Message parsed;
    const ParseResult r = parse_message(bytes, v, parsed, ParseMode::Strict);
    ASSERT_TRUE(r.ok()) << "case " << i << ": " << r.error.message();
    ASSERT_EQ(parsed, message) << "case " << i << " id " << message.index();
  }
}

INSTANTIATE_TEST_SUITE_P(AllVersions, NatNetRoundTrip, ::testing::ValuesIn(kVersions),
                         [](const auto& param_info) {
                           return "v" + std::to_string(param_info.param.major) + "_" +
                                  std::to_string(param_info.param.minor);
                         });

//! Payload size of an empty frame, worked out by hand from the spec's §5 table: checks the
//! version table itself, independently of the parser/encoder agreeing with each other.
TEST(NatNetVersionTable, EmptyFramePayloadSizesMatchTheSpec) {
  const std::vector<std::pair<NatNetVersion, std::size_t>> expected{
      {{2, 0}, 32}, {{2, 5}, 40}, {{2, 6}, 46}, {{2, 7}, 50}, {{2, 9}, 54},
      {{2, 11}, 58}, {{3, 0}, 78}, {{4, 0}, 78}, {{4, 1}, 122}, {{4, 2}, 122}};
  std::vector<std::byte> bytes;
  for (const auto& [v, size] : expected) {
    ASSERT_FALSE(encode_frame(Frame{}, v, bytes));
    EXPECT_EQ(bytes.size() - 4, size) << v.to_string();
  }
}

TEST(NatNetVersionTable, RigidBodyRecordSizesMatchTheSpec) {
  Frame f;
  f.rigid_bodies.resize(1);
  std::vector<std::byte> empty;
  std::vector<std::byte> one;
  // id+pos+quat = 32; <3.0: +4 nM; 2.0+: +4 mean error; 2.6+: +2 params.
  for (auto [v, size] : std::vector<std::pair<NatNetVersion, std::size_t>>{
           {{2, 5}, 40}, {{2, 6}, 42}, {{3, 0}, 38}, {{4, 2}, 38}}) {
    ASSERT_FALSE(encode_frame(Frame{}, v, empty));
    ASSERT_FALSE(encode_frame(f, v, one));
    EXPECT_EQ(one.size() - empty.size(), size) << v.to_string();
  }
}

TEST(NatNetVersion, ParsesText) {
  EXPECT_EQ(NatNetVersion::parse("3.0"), (NatNetVersion{3, 0}));
  EXPECT_EQ(NatNetVersion::parse("4.2.0.0"), (NatNetVersion{4, 2}));
  EXPECT_EQ(NatNetVersion::parse("2.10"), (NatNetVersion{2, 10}));
  EXPECT_FALSE(NatNetVersion::parse("3"));
  EXPECT_FALSE(NatNetVersion::parse("x.1"));
  EXPECT_FALSE(NatNetVersion::parse("3.0b"));
  EXPECT_FALSE(NatNetVersion::parse("300.0"));
}

}  // namespace
}  // namespace legik::natnet
