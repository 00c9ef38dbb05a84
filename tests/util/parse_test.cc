#include "df3d/util/parse.h"

#include <gtest/gtest.h>

#include <cmath>

namespace df3d {
namespace {

TEST(ParseInt, AcceptsWholeIntegersOnly) {
  EXPECT_EQ(ParseInt("42"), 42);
  EXPECT_EQ(ParseInt(" -7 "), -7);
  EXPECT_EQ(ParseInt("+3"), 3);
  EXPECT_FALSE(ParseInt(""));
  EXPECT_FALSE(ParseInt("4.5"));
  EXPECT_FALSE(ParseInt("12abc"));
  EXPECT_FALSE(ParseInt("99999999999999999999"));
}

TEST(ParseDouble, AcceptsNumbersAndNaNSpellings) {
  EXPECT_DOUBLE_EQ(*ParseDouble("555.0000"), 555.0);
  EXPECT_DOUBLE_EQ(*ParseDouble("-1.5e-3"), -1.5e-3);
  EXPECT_TRUE(std::isnan(*ParseDouble("NaN")));
  EXPECT_TRUE(std::isnan(*ParseDouble("nan")));
  EXPECT_TRUE(std::isinf(*ParseDouble("inf")));
  EXPECT_FALSE(ParseDouble(""));
  EXPECT_FALSE(ParseDouble("1.2.3"));
  EXPECT_FALSE(ParseDouble("x"));
}

TEST(IsMissingValue, RecognisesPandasSpellings) {
  for (const char* text : {"", " ", "nan", "NaN", "NAN", "-nan"}) EXPECT_TRUE(IsMissingValue(text)) << text;
  EXPECT_FALSE(IsMissingValue("0"));
}

}  // namespace
}  // namespace df3d
