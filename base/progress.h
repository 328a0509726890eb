// Progress reporting from long library work. Modules never print; they call
// this with (done, total) and the command line draws a bar.
#pragma once

#include <functional>
#include <string>

namespace aeroscan {

using ProgressCallback = std::function<void(const std::string& stage, long done, long total)>;

}  // namespace aeroscan
