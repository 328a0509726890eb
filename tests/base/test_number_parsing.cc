#include <gtest/gtest.h>

#include "base/number_parsing.h"

namespace aeroscan {
namespace {

TEST(ParseNumber, ReadsAWholeFiniteNumber) {
  EXPECT_EQ(ParseNumber("12"), 12.0);
  EXPECT_EQ(ParseNumber("-90.00"), -90.0);
  EXPECT_EQ(ParseNumber("+44.47"), 44.47);  // DJI writes an explicit plus
  EXPECT_EQ(ParseNumber("1e-9"), 1e-9);
  EXPECT_EQ(ParseNumber("45.03159568"), 45.03159568);
}

TEST(ParseNumber, RefusesAnythingElse) {
  for (const char* text : {"", "+", "-", "50x", "1,5", " 3", "3 ", "++1", "+-1", "nan", "inf",
                           "-inf", "1e999", "0x10", "one"}) {
    EXPECT_FALSE(ParseNumber(text).has_value()) << "'" << text << "'";
  }
}

}  // namespace
}  // namespace aeroscan
