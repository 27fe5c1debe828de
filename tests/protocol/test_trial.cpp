#include "protocol/trial.hpp"

#include <gtest/gtest.h>

namespace legik {
namespace {

TEST(Trial, FindReturnsFirstOfDuplicateLabels) {
  Trial t;
  t.labels = {"LASI", "LKNE", "LASI"};
  ASSERT_TRUE(t.find("LASI").has_value());
  EXPECT_EQ(*t.find("LASI"), 0U);
  EXPECT_EQ(*t.find("LKNE"), 1U);
  EXPECT_FALSE(t.find("RKNE").has_value());
}

TEST(Trial, FrameViewsAreFrameMajor) {
  Trial t;
  t.labels = {"A", "B"};
  t.frame_count = 2;
  t.markers = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}, Marker::missing()};
  EXPECT_DOUBLE_EQ(t.frame(1)[0].x, 7.0);
  EXPECT_FALSE(t.frame(1)[1].valid());
  EXPECT_TRUE(t.frame(0)[1].valid());
}

TEST(Trial, UnitsConvertToMetres) {
  EXPECT_DOUBLE_EQ(*metres_per_unit("mm"), 1e-3);
  EXPECT_DOUBLE_EQ(*metres_per_unit("mm  "), 1e-3);
  EXPECT_DOUBLE_EQ(*metres_per_unit("M"), 1.0);
  EXPECT_DOUBLE_EQ(*metres_per_unit("cm"), 1e-2);
  EXPECT_FALSE(metres_per_unit("furlong").has_value());
}

}  // namespace
}  // namespace legik
