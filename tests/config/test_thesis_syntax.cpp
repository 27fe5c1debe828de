#include "config/thesis_syntax.hpp"

#include <string>

#include <gtest/gtest.h>

#include "config/config_error.hpp"

namespace legik {
namespace {

std::string list_error(const std::string& text) {
  try {
    (void)parse_joint_list(text, "--joints-left");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string constraint_error(const std::string& text) {
  try {
    (void)parse_joint_constraints(text, "--joints-constraints-right");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(JointList, IndicesAndLabelsInTheGivenOrder) {
  const auto joints = parse_joint_list("{3;0;LKNE;L.Toe}", "--joints-left");
  ASSERT_EQ(joints.size(), 4u);
  EXPECT_EQ(joints[0].index, 3u);
  EXPECT_EQ(joints[1].index, 0u);
  EXPECT_EQ(joints[2].label, "LKNE");
  EXPECT_FALSE(joints[2].index);
  EXPECT_EQ(joints[3].label, "L.Toe");
}

TEST(JointList, SpacesAroundTokensAreIgnoredLabelsMayContainSpaces) {
  const auto joints = parse_joint_list(" { r asis ; r knee 1;AbcdeFghijk:LKNE } ", "--joints-right");
  ASSERT_EQ(joints.size(), 3u);
  EXPECT_EQ(joints[0].label, "r asis");
  EXPECT_EQ(joints[1].label, "r knee 1");
  EXPECT_EQ(joints[2].label, "AbcdeFghijk:LKNE");
}

TEST(JointList, MalformedFormsSayWhatWasExpectedWhere) {
  const std::string ex = " (e.g. {LASI;LKNE;LANK;LTOE})";
  EXPECT_EQ(list_error(""), "--joints-left: expected '{' to open the joint list at character 1, got the end of the value" + ex);
  EXPECT_EQ(list_error("0;1;2;3"), "--joints-left: expected '{' to open the joint list at character 1, got '0'" + ex);
  EXPECT_EQ(list_error("{0,1,2,3}"),
            "--joints-left: expected ';' between joints or '}' at character 3, got ','; joints are separated by ';', "
            "not ','" + ex);
  EXPECT_EQ(list_error("{0;1;2;3"),
            "--joints-left: expected ';' between joints or '}' to close the list at character 9, got the end of the "
            "value" + ex);
  EXPECT_EQ(list_error("{0;;2}"),
            "--joints-left: expected a joint (a 0-based point index or a point label) at character 4, got ';'" + ex);
  EXPECT_EQ(list_error("{}"),
            "--joints-left: expected a joint (a 0-based point index or a point label) at character 2, got '}'" + ex);
  EXPECT_EQ(list_error("{0;1;}"),
            "--joints-left: expected a joint (a 0-based point index or a point label) at character 6, got '}'" + ex);
  EXPECT_EQ(list_error("{0;1}x"), "--joints-left: expected nothing after the closing '}' at character 6, got 'x'" + ex);
  EXPECT_EQ(list_error("{0;1}}"), "--joints-left: expected nothing after the closing '}' at character 6, got '}'" + ex);
  EXPECT_EQ(list_error("{0;[1]}"),
            "--joints-left: expected a joint (a 0-based point index or a point label) at character 4, got '['" + ex);
  EXPECT_EQ(list_error("{{0;1}}"),
            "--joints-left: expected a joint (a 0-based point index or a point label) at character 2, got '{'" + ex);
}

TEST(JointConstraints, ParsesTheThesisTable) {
  const auto cs = parse_joint_constraints("{LGT->[10.0,10.0,10.0,10.0];LLE->[30,30,1,1];7 -> [ 0, 0.5 ,0,180 ]}",
                                          "--joints-constraints-left");
  ASSERT_EQ(cs.size(), 3u);
  EXPECT_EQ(cs[0].joint.label, "LGT");
  EXPECT_DOUBLE_EQ(cs[1].up_deg, 30.0);
  EXPECT_DOUBLE_EQ(cs[1].down_deg, 30.0);
  EXPECT_DOUBLE_EQ(cs[1].left_deg, 1.0);
  EXPECT_DOUBLE_EQ(cs[1].right_deg, 1.0);
  EXPECT_EQ(cs[2].joint.index, 7u);
  EXPECT_DOUBLE_EQ(cs[2].down_deg, 0.5);
  EXPECT_DOUBLE_EQ(cs[2].right_deg, 180.0);
  EXPECT_TRUE(parse_joint_constraints("{ }", "--joints-constraints-left").empty());
}

TEST(JointConstraints, MalformedFormsSayWhatWasExpectedWhere) {
  const std::string opt = "--joints-constraints-right: ";
  const std::string ex = " (e.g. {LKNE->[30,30,1,1];LANK->[10,10,10,10]})";
  EXPECT_EQ(constraint_error("LKNE->[30,30,1,1]"), opt + "expected '{' to open the constraint list at character 1, got 'L'" + ex);
  EXPECT_EQ(constraint_error("{LKNE->[30;30;1;1]}"),
            opt + "expected ',' between angles at character 11, got ';'; angles are separated by ',', joints by ';'" + ex);
  EXPECT_EQ(constraint_error("{LKNE->[30,30,1]}"),
            opt + "expected ',' and 4 angles [up,down,left,right] at character 16, got ']'; got only 3" + ex);
  EXPECT_EQ(constraint_error("{LKNE->[30,30,1,1,5]}"),
            opt + "expected ']' after the 4th angle at character 18, got ','; exactly 4 angles: [up,down,left,right]" + ex);
  EXPECT_EQ(constraint_error("{LKNE[30,30,1,1]}"), opt + "expected \"->\" between the joint and its angles at character 6, got '['" + ex);
  EXPECT_EQ(constraint_error("{LKNE->30,30,1,1}"), opt + "expected '[' to open the angle list [up,down,left,right] at character 8, got '3'" + ex);
  EXPECT_EQ(constraint_error("{LKNE->[30,30,1,1],LANK->[1,1,1,1]}"),
            opt + "expected ';' between joints or '}' at character 19, got ','; joints are separated by ';', angles by ','" + ex);
  EXPECT_EQ(constraint_error("{LKNE->[up,30,1,1]}"), opt + "expected an angle in degrees (a number) at character 9, got 'u'" + ex);
  EXPECT_EQ(constraint_error("{->[1,1,1,1]}"),
            opt + "expected a joint (a 0-based point index or a point label) at character 2, got '-'" + ex);
  EXPECT_EQ(constraint_error("{LKNE->[1,1,1,1]"),
            opt + "expected ';' between joints or '}' to close the list at character 17, got the end of the value" + ex);
  EXPECT_EQ(constraint_error("{LKNE->[200,1,1,1]}"),
            opt + "angle 200 at character 9 is out of range: angles are degrees within [0, 180]");
  EXPECT_EQ(constraint_error("{LKNE->[-5,1,1,1]}"),
            opt + "angle -5 at character 9 is out of range: angles are degrees within [0, 180]");
  EXPECT_EQ(constraint_error("{LKNE->[nan,1,1,1]}"),
            opt + "angle nan at character 9 is out of range: angles are degrees within [0, 180]");
  EXPECT_EQ(constraint_error("{LKNE->[1,1,1,1];LKNE->[2,2,2,2]}"), opt + "joint LKNE is constrained twice");
}

}  // namespace
}  // namespace legik
