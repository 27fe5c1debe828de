#include "config/chain_config.hpp"

#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config/config_error.hpp"
#include "config/leg_setup.hpp"
#include "config/load_config.hpp"
#include "config/resolve_chain.hpp"

namespace legik {
namespace {

//! The message of the ConfigError that parsing `text` throws ("" if it does not throw).
std::string error_of(const std::string& text) {
  try {
    (void)parse_chain_config(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ChainConfig, DocumentedExampleLoads) {
  const ChainConfig c = load_chain_config(std::string(LEGIK_SOURCE_DIR) + "/config/examples/lower_body.json");
  EXPECT_EQ(c.markerset, "plugin-gait");
  EXPECT_EQ(c.model, "thesis");
  EXPECT_EQ(c.variant, "constrained");
  EXPECT_EQ(c.algorithm, "fabrik");
  ASSERT_TRUE(c.left && c.right);
  ASSERT_EQ(c.left->joints.size(), 4u);
  EXPECT_EQ(c.left->joints[0].label, "LASI");
  EXPECT_EQ(c.left->joints[3].label, "LTOE");
  ASSERT_EQ(c.left->constraints.size(), 2u);
  EXPECT_EQ(c.calibration.kind, CalibrationKind::Frames);
  EXPECT_EQ(c.calibration.frames, 20u);
  EXPECT_DOUBLE_EQ(c.solver.tolerance_m, 1e-4);
  EXPECT_EQ(c.solver.max_iterations, 30);
}

TEST(ChainConfig, KeepsJointOrderAndIndices) {
  const auto c = parse_chain_config(R"({"chains": {"left": {"joints": [7, "LKNE", 2, "L.Toe"]}}})");
  ASSERT_TRUE(c.left);
  ASSERT_EQ(c.left->joints.size(), 4u);
  EXPECT_EQ(c.left->joints[0].index, 7u);
  EXPECT_EQ(c.left->joints[1].label, "LKNE");
  EXPECT_EQ(c.left->joints[2].index, 2u);
  EXPECT_EQ(c.left->joints[3].label, "L.Toe");
  EXPECT_FALSE(c.right);
}

TEST(ChainConfig, DefaultsForAnEmptyObject) {
  const auto c = parse_chain_config("{}");
  EXPECT_EQ(c.markerset, "auto");
  EXPECT_EQ(c.model, "auto");
  EXPECT_EQ(c.variant, "auto");
  EXPECT_EQ(c.algorithm, "fabrik");
  EXPECT_EQ(c.calibration.kind, CalibrationKind::Default);
}

// --model auto: the most accurate model the labels allow; given names are kept exactly.
const std::vector<std::string> kFullPlugInGait = {"LASI", "RASI", "LPSI", "RPSI", "LKNE", "RKNE", "LANK", "RANK",
                                                  "LHEE", "RHEE", "LTOE", "RTOE"};
const std::vector<std::string> kChainOnly = {"LASI", "RASI", "LKNE", "RKNE", "LHEE", "RHEE", "LTOE", "RTOE"};

TEST(ResolveModel, AutoIsTrackedWhereItsMarkersExistElseThesisWithThePrior) {
  std::string why;
  const ChainConfig tracked = resolve_model(ChainConfig{}, kFullPlugInGait, &why);
  EXPECT_EQ(tracked.model, "tracked");
  EXPECT_NE(why.find("model auto: tracked"), std::string::npos) << why;
  const ChainConfig thesis = resolve_model(ChainConfig{}, kChainOnly, &why);
  EXPECT_EQ(thesis.model, "thesis");
  EXPECT_EQ(thesis.variant, "prior");
  EXPECT_NE(why.find("no pelvis and foot clusters"), std::string::npos) << why;
  // Resolving again changes nothing and says nothing.
  const ChainConfig again = resolve_model(thesis, kFullPlugInGait, &why);
  EXPECT_EQ(again.model, "thesis");
  EXPECT_EQ(again.variant, "prior");
  EXPECT_TRUE(why.empty()) << why;
}

TEST(ResolveModel, AVariantChainsOrConstraintsMeanTheThesisModel) {
  ChainConfig c;
  c.variant = "sacrum";
  EXPECT_EQ(resolve_model(c, kFullPlugInGait).model, "thesis");
  EXPECT_EQ(resolve_model(c, kFullPlugInGait).variant, "sacrum");
  ChainConfig chains = parse_chain_config(
      R"({"chains": {"left": {"joints": ["LASI","LKNE","LHEE","LTOE"]}, "right": {"joints": ["RASI","RKNE","RHEE","RTOE"]}}})");
  const ChainConfig explicit_chains = resolve_model(chains, kFullPlugInGait);
  EXPECT_EQ(explicit_chains.model, "thesis");
  EXPECT_EQ(explicit_chains.variant, "prior");
  ChainConfig limited;
  limited.left = ChainSpec{{}, {JointConstraint{parse_joint_ref("LKNE"), 30, 30, 1, 1}}};
  const ChainConfig constrained = resolve_model(limited, kFullPlugInGait);
  EXPECT_EQ(constrained.model, "thesis");
  EXPECT_EQ(constrained.variant, "constrained");
}

TEST(ResolveModel, AGivenModelKeepsItsExactBehaviour) {
  ChainConfig thesis;
  thesis.model = "thesis";
  std::string why = "x";
  const ChainConfig r = resolve_model(thesis, kFullPlugInGait, &why);
  EXPECT_EQ(r.model, "thesis");
  EXPECT_EQ(r.variant, "unconstrained") << "--model thesis alone is the thesis's own run";
  EXPECT_TRUE(why.empty());
  ChainConfig tracked;
  tracked.model = "tracked";
  EXPECT_EQ(resolve_model(tracked, kChainOnly).model, "tracked") << "a given model is not second-guessed";
}

TEST(ResolveModel, AGivenMarkerSetDecidesWhetherTrackedApplies) {
  ChainConfig c;
  c.markerset = "plugin-gait";
  EXPECT_EQ(resolve_model(c, kFullPlugInGait).model, "tracked");
  c.markerset = "optitrack-baseline";
  EXPECT_EQ(resolve_model(c, kFullPlugInGait).model, "thesis");
}

TEST(ChainConfig, RoundTripsThroughJson) {
  const auto a = load_chain_config(std::string(LEGIK_SOURCE_DIR) + "/config/examples/lower_body.json");
  const auto b = chain_config_from_json(to_json(a));
  EXPECT_EQ(to_json(a), to_json(b));
  EXPECT_EQ(b.left->constraints, a.left->constraints);
}

TEST(ChainConfig, CalibrationForms) {
  EXPECT_EQ(parse_chain_config(R"({"calibration": {"seconds": 0.5}})").calibration.kind, CalibrationKind::Seconds);
  const auto t = parse_chain_config(R"({"calibration": {"trial": "static.c3d"}})");
  EXPECT_EQ(t.calibration.kind, CalibrationKind::Trial);
  EXPECT_EQ(t.calibration.trial, "static.c3d");
}

TEST(ChainConfig, ExactErrorMessages) {
  EXPECT_EQ(error_of(R"({"algoritm": "fabrik"})"),
            "/algoritm: unknown key (expected one of: markerset, model, variant, algorithm, chains, "
            "calibration, solver)");
  EXPECT_EQ(error_of(R"({"algorithm": "newton"})"),
            "/algorithm: unknown value \"newton\" (expected one of: fabrik, ccd, analytic, lsq)");
  EXPECT_EQ(error_of(R"({"markerset": 3})"), "/markerset: expected a string, got 3");
  EXPECT_EQ(error_of(R"({"chains": {"middle": {}}})"), "/chains/middle: unknown key (expected one of: left, right)");
  EXPECT_EQ(error_of(R"({"chains": {"left": {"joints": ["LASI", true]}}})"),
            "/chains/left/joints/1: expected a point label (non-empty string) or a 0-based point index "
            "(non-negative integer), got true");
  EXPECT_EQ(error_of(R"({"chains": {"left": {"joints": ["LASI", -1]}}})"),
            "/chains/left/joints/1: expected a point label (non-empty string) or a 0-based point index "
            "(non-negative integer), got -1");
  EXPECT_EQ(error_of(R"({"chains": {"left": {"joints": ["LASI"]}}})"),
            "/chains/left/joints: a chain needs at least 2 joints (root and tip), got 1");
  EXPECT_EQ(error_of(R"({"chains": {"left": {"joints": ["A", "B", "A"]}}})"),
            "/chains/left/joints/2: joint A appears twice in the chain");
  EXPECT_EQ(error_of(R"({"chains": {"left": {"joints": ["A", "B"], "constraints": {"B": {"up": 200, "down": 0, "left": 0, "right": 0}}}}})"),
            "/chains/left/constraints/B/up: value 200 is out of range [0.0, 180.0]");
  EXPECT_EQ(error_of(R"({"chains": {"left": {"joints": ["A", "B"], "constraints": {"B": {"up": 1, "down": 0, "left": 0}}}}})"),
            "/chains/left/constraints/B: missing key \"right\" (degrees)");
  EXPECT_EQ(error_of(R"({"chains": {"left": {"joints": ["A", "B"], "constraints": {"B": {"up": 1, "down": 0, "left": 0, "right": 0, "twist": 0}}}}})"),
            "/chains/left/constraints/B/twist: unknown key (expected one of: up, down, left, right)");
  EXPECT_EQ(error_of(R"({"calibration": {"frames": 10, "seconds": 1}})"),
            "/calibration: expected exactly one of: frames, seconds, trial");
  EXPECT_EQ(error_of(R"({"calibration": {"frames": 0}})"), "/calibration/frames: value 0 is out of range [1, 100000000]");
  EXPECT_EQ(error_of(R"({"calibration": {"frames": 1.5}})"), "/calibration/frames: expected an integer, got 1.5");
  EXPECT_EQ(error_of(R"({"calibration": {"seconds": -1}})"), "/calibration/seconds: value -1 is out of range (0.0, 1000000.0]");
  EXPECT_EQ(error_of(R"({"calibration": {"trial": ""}})"), "/calibration/trial: expected a file path (non-empty string), got \"\"");
  EXPECT_EQ(error_of(R"({"solver": {"tolerance": 0}})"), "/solver/tolerance: value 0 is out of range (0.0, 0.1]");
  EXPECT_EQ(error_of(R"({"solver": {"max_iterations": 0}})"), "/solver/max_iterations: value 0 is out of range [1, 10000]");
  EXPECT_EQ(error_of(R"({"solver": {"max_iter": 5}})"), "/solver/max_iter: unknown key (expected one of: tolerance, max_iterations)");
  EXPECT_EQ(error_of("[1, 2]"), "expected an object, got an array");
}

TEST(ChainConfig, PointerEscapesKeys) {
  EXPECT_EQ(error_of(R"({"a/b~c": 1})").substr(0, 10), "/a~1b~0c: ");
}

TEST(ChainConfig, SyntaxErrorNamesLineAndColumn) {
  const std::string msg = error_of("{\n  \"model\": \"thesis\",,\n}");
  EXPECT_EQ(msg.rfind("invalid JSON: parse error at line 2, column ", 0), 0u) << msg;
}

// Found by fuzz_config: nlohmann throws out_of_range (not parse_error) for a number that
// overflows a double, which escaped as a non-ConfigError without the "invalid JSON" context.
TEST(ChainConfig, NumberTooLargeForADoubleIsAConfigError) {
  EXPECT_EQ(error_of(R"({"solver": {"tolerance": 1e400}})"),
            "invalid JSON: number overflow parsing '1e400'");
}

// Found by fuzz_config: "1" and "01" both name point index 1; the second constraint silently
// replaced the first and --print-config showed only one.
TEST(ChainConfig, AJointConstrainedTwiceIsAnError) {
  EXPECT_EQ(error_of(R"({"chains": {"left": {"joints": ["A", "B"], "constraints": {
                "1": {"up": 1, "down": 1, "left": 1, "right": 1},
                "01": {"up": 2, "down": 2, "left": 2, "right": 2}}}}})"),
            "/chains/left/constraints/1: joint 1 is constrained twice (two keys name point index 1)");
}

TEST(ChainConfig, MissingFileNamesTheFile) {
  try {
    (void)load_chain_config("/nonexistent/legik.json");
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "cannot open config file /nonexistent/legik.json");
  }
}

const std::vector<std::string> kLabels{"LASI", "RASI", "LKNE", "RKNE", "LHEE", "RHEE", "LTOE", "RTOE"};
const ChainOrigin kOrigin{"--joints-left", "--joints-constraints-left"};

std::string resolve_error(const ChainSpec& spec) {
  try {
    (void)resolve_chain("left", spec, kLabels, kOrigin, "walk.c3d");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ResolveChain, MixesLabelsAndIndicesInTheGivenOrder) {
  ChainSpec spec;
  spec.joints = {parse_joint_ref("6"), parse_joint_ref("LHEE"), parse_joint_ref("2"), parse_joint_ref("LASI")};
  spec.constraints = {JointConstraint{parse_joint_ref("LKNE"), 30, 30, 1, 1}};
  const auto r = resolve_chain("left", spec, kLabels, kOrigin, "walk.c3d");
  EXPECT_EQ(r.points, (std::vector<std::size_t>{6, 4, 2, 0}));
  EXPECT_EQ(r.labels, (std::vector<std::string>{"LTOE", "LHEE", "LKNE", "LASI"}));
  ASSERT_EQ(r.limits.size(), 4u);
  EXPECT_FALSE(r.limits[0]);
  ASSERT_TRUE(r.limits[2]);
  EXPECT_DOUBLE_EQ(r.limits[2]->up_deg, 30.0);
}

TEST(ResolveChain, BadJointsNameTheOptionAndFile) {
  ChainSpec spec;
  spec.joints = {parse_joint_ref("LASI"), parse_joint_ref("LKNX")};
  EXPECT_EQ(resolve_error(spec), "--joints-left: unknown joint \"LKNX\": no point with this label in walk.c3d "
                                 "(`legik inspect` lists them)");
  spec.joints = {parse_joint_ref("LASI"), parse_joint_ref("8")};
  EXPECT_EQ(resolve_error(spec), "--joints-left: point index 8 is out of range: walk.c3d has 8 points (0..7; "
                                 "`legik inspect` lists them)");
  spec.joints = {parse_joint_ref("LASI"), parse_joint_ref("0")};
  EXPECT_EQ(resolve_error(spec), "--joints-left: joint 0 (point 0 LASI) appears twice in the chain");
  spec.joints = {parse_joint_ref("LASI")};
  EXPECT_EQ(resolve_error(spec), "--joints-left: the left chain needs at least 2 joints (root and tip), got 1");
  spec.joints = {parse_joint_ref("LASI"), parse_joint_ref("LKNE")};
  spec.constraints = {JointConstraint{parse_joint_ref("LHEE"), 1, 1, 1, 1}};
  EXPECT_EQ(resolve_error(spec), "--joints-constraints-left: constraint for joint LHEE (LHEE), which is not in "
                                 "the left chain {LASI;LKNE}");
}

}  // namespace
}  // namespace legik
