#include "base/number_parsing.h"

#include <charconv>
#include <cmath>

namespace aeroscan {

std::optional<double> ParseNumber(std::string_view text) {
  // One sign at most: from_chars reads no '+' of its own, and "+-1" must not
  // pass as -1 once the '+' is gone.
  if (!text.empty() && text.front() == '+') {
    text.remove_prefix(1);
    if (!text.empty() && text.front() == '-') return std::nullopt;
  }
  double value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size() ||
      !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

}  // namespace aeroscan
