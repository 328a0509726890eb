// One format for every bad option aeroscan reports: an options struct's
// Check() names the struct, the field, its value and the rule it broke,
//   SgmOptions::p2 = 3: must be >= p1 (8)
// with numbers printed so that they read back exactly (1e-09, not 0.000000).
#pragma once

#include <fmt/format.h>

#include <string>
#include <string_view>
#include <type_traits>

#include "base/error.h"

namespace aeroscan {

// A value as an option message shows it: numbers in their shortest exact
// form, text as it is ('' when empty, so the message still shows it).
template <typename T>
std::string FormatOptionValue(const T& value) {
  if constexpr (std::is_convertible_v<const T&, std::string_view>) {
    const std::string_view text(value);
    return text.empty() ? std::string("''") : std::string(text);
  } else {
    return fmt::format("{}", value);
  }
}

// The checks of one options struct:
//   const OptionCheck check("SgmOptions");
//   check.Require(p2 >= p1, "p2", p2, fmt::format("must be >= p1 ({})", p1));
class OptionCheck {
 public:
  explicit OptionCheck(std::string owner) : owner_(std::move(owner)) {}

  // Throws BadInputError "OWNER::field = value: rule" unless ok.
  template <typename T>
  void Require(bool ok, std::string_view field, const T& value, std::string_view rule) const {
    if (!ok) Fail(field, value, rule);
  }

  template <typename T>
  [[noreturn]] void Fail(std::string_view field, const T& value, std::string_view rule) const {
    Throw(field, FormatOptionValue(value), rule);
  }

 private:
  [[noreturn]] void Throw(std::string_view field, const std::string& value,
                          std::string_view rule) const;

  std::string owner_;
};

}  // namespace aeroscan
