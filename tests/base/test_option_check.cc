#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "base/option_check.h"

namespace aeroscan {
namespace {

std::string Message(const std::function<void()>& check) {
  try {
    check();
  } catch (const BadInputError& e) {
    return e.what();
  }
  return "";
}

TEST(OptionCheck, NamesOwnerFieldValueAndRule) {
  const OptionCheck check("SgmOptions");
  EXPECT_EQ(Message([&] { check.Require(3 >= 8, "p2", 3, "must be >= p1 (8)"); }),
            "SgmOptions::p2 = 3: must be >= p1 (8)");
  EXPECT_EQ(Message([&] { check.Require(true, "p2", 3, "never shown"); }), "");
}

TEST(OptionCheck, PrintsNumbersSoTheyReadBackExactly) {
  const OptionCheck check("MvsOptions");
  EXPECT_EQ(Message([&] { check.Fail("depth_margin", 1e-9, "must be > 0"); }),
            "MvsOptions::depth_margin = 1e-09: must be > 0");
  EXPECT_EQ(Message([&] { check.Fail("scale", 0.1, "r"); }), "MvsOptions::scale = 0.1: r");
  EXPECT_EQ(Message([&] { check.Fail("scale", std::nan(""), "r"); }), "MvsOptions::scale = nan: r");
  EXPECT_EQ(Message([&] { check.Fail("threads", -2, "r"); }), "MvsOptions::threads = -2: r");
}

TEST(OptionCheck, ShowsTextAndAnEmptyValue) {
  const OptionCheck check("ExportOptions");
  EXPECT_EQ(Message([&] { check.Fail("firmware", std::string("inav"), "use px4 or ardupilot"); }),
            "ExportOptions::firmware = inav: use px4 or ardupilot");
  EXPECT_EQ(Message([&] { check.Fail("name", std::string(), "must be a file name"); }),
            "ExportOptions::name = '': must be a file name");
}

}  // namespace
}  // namespace aeroscan
