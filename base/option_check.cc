#include "base/option_check.h"

namespace aeroscan {

void OptionCheck::Throw(std::string_view field, const std::string& value,
                        std::string_view rule) const {
  throw BadInputError(fmt::format("{}::{} = {}: {}", owner_, field, value, rule));
}

}  // namespace aeroscan
