// Numbers read from text the user or a file gave: one strict rule for the
// command line, mission files and photo metadata alike.
#pragma once

#include <optional>
#include <string_view>

namespace aeroscan {

// The whole text as one finite number: an optional leading '+', then what
// std::from_chars reads, and nothing after it. "12m", "1,5", " 3", "nan",
// "inf" and "" give nullopt; callers trim first where blanks may surround it.
std::optional<double> ParseNumber(std::string_view text);

}  // namespace aeroscan
